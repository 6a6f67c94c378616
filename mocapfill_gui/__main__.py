"""``mocapfill-gui [FILE.c3d] [--prior DB] [--demo]``: start the review application."""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from pathlib import Path


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="mocapfill-gui", description="Review and fill gaps in motion-capture takes (C3D).")
    p.add_argument("file", nargs="?", metavar="FILE.c3d", help="C3D take to open")
    p.add_argument(
        "--prior", action="append", metavar="DB", help="prior database folder, C3D take or folder of takes (repeatable)"
    )
    p.add_argument("--demo", action="store_true", help="open the built-in synthetic demonstration")
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages (also on stderr)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    started = time.perf_counter()
    argv = sys.argv[1:] if argv is None else argv
    from mocapfill_gui.core.load_guard import run_child_if_asked

    child = run_child_if_asked(argv)  # a frozen bundle re-runs itself to read a take
    if child is not None:
        return child
    args = parse_args(argv)
    from mocapfill_gui import __version__
    from mocapfill_gui.core import logs

    log_path = logs.setup("mocapfill-gui", verbose=args.verbose)
    logging.getLogger(__name__).info("mocapfill-gui %s started (log %s)", __version__, log_path)
    from PySide6 import QtCore, QtWidgets

    from mocapfill_gui.gui.main_window import MainWindow

    QtCore.QCoreApplication.setOrganizationName("mocapfill")
    QtCore.QCoreApplication.setApplicationName("mocapfill")
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([sys.argv[0]])
    icon = Path(__file__).resolve().parents[1] / "resources" / "mocapfill.svg"
    if icon.is_file():  # a source checkout; installed packages get the icon from the desktop entry
        from PySide6 import QtGui

        app.setWindowIcon(QtGui.QIcon(str(icon)))
    win = MainWindow()
    _report_unexpected_errors(win)
    win.show()
    if args.prior:
        win.set_prior(args.prior, check=False, remember=False)
    if args.demo:
        win.open_demo()
    elif args.file:
        win.open_take(args.file)
    if args.prior:
        win.set_prior(args.prior, remember=False)
    smoke = os.environ.get("MOCAPFILL_SMOKE_EXIT_MS")
    if smoke:  # packaging and CI check: report what is open, then quit

        def report_and_quit():
            gaps = len(win.session.gaps) if win.session else 0
            print(
                f"window: {win.windowTitle()} | gaps: {gaps} | ready after {time.perf_counter() - started:.2f} s",
                flush=True,
            )
            win.close()
            app.quit()

        QtCore.QTimer.singleShot(int(smoke), report_and_quit)
    return app.exec()


def _report_unexpected_errors(win) -> None:
    """A bug in a slot shows a message and the application keeps running (and autosaving)."""
    import traceback

    from mocapfill_gui.gui import dialogs

    def hook(kind, value, tb):
        logging.getLogger("mocapfill_gui.gui").critical("unexpected error", exc_info=(kind, value, tb))
        traceback.print_exception(kind, value, tb)
        text = "".join(traceback.format_exception(kind, value, tb, limit=6))
        dialogs.message(win, "error", "Unexpected error", f"{value}\n\nYour review is autosaved.\n\n{text}")

    sys.excepthook = hook


if __name__ == "__main__":
    sys.exit(main())
