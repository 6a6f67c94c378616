"""``mocapfill-gui [FILE.c3d] [--prior DB] [--demo]``: start the review application."""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="mocapfill-gui", description="Review and fill gaps in motion-capture takes (C3D).")
    p.add_argument("file", nargs="?", metavar="FILE.c3d", help="C3D take to open")
    p.add_argument(
        "--prior", action="append", metavar="DB", help="prior database folder, C3D take or folder of takes (repeatable)"
    )
    p.add_argument("--demo", action="store_true", help="open the built-in synthetic demonstration")
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages (also on stderr)")
    p.add_argument(
        "--self-test",
        metavar="FOLDER",
        help="check this installation: open the demo and a take (FILE, else the demo's), fill it with every "
        "method, export into FOLDER, print a JSON report and quit (exit 0 when everything worked)",
    )
    p.add_argument(
        "--install-desktop",
        action="store_true",
        help="Linux: add mocapfill to this user's application menu and open .c3d files with it, then quit",
    )
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    started = time.perf_counter()
    argv = sys.argv[1:] if argv is None else argv
    from mocapfill_gui import process_modes

    role = process_modes.run_if_asked(argv)  # a frozen bundle re-runs itself to read a take or as auto's helper
    if role is not None:
        return role
    args = parse_args(argv)
    if args.install_desktop:
        return _install_desktop()
    from mocapfill_gui import __version__
    from mocapfill_gui.core import logs

    log_path = logs.setup("mocapfill-gui", verbose=args.verbose)
    logging.getLogger(__name__).info("mocapfill-gui %s started (log %s)", __version__, log_path)
    from PySide6 import QtCore, QtGui, QtWidgets

    QtCore.QCoreApplication.setOrganizationName("mocapfill")
    QtCore.QCoreApplication.setApplicationName("mocapfill")
    running = QtWidgets.QApplication.instance()
    app = running if isinstance(running, QtWidgets.QApplication) else QtWidgets.QApplication([sys.argv[0]])
    from mocapfill_gui.desktop import ICON, resource

    app.setWindowIcon(QtGui.QIcon(str(resource(ICON))))
    QtGui.QGuiApplication.setDesktopFileName("mocapfill-gui")  # windows belong to the desktop entry
    splash = _splash(resource(ICON))  # on screen before the engine's imports (seconds on a busy machine)
    from mocapfill_gui.gui.window.main_window import MainWindow

    win = MainWindow()
    _report_unexpected_errors(win)
    win.show()
    splash.finish(win)
    if args.self_test:  # unattended: a dialog is a failure, never a wait
        from mocapfill_gui.gui import dialogs
        from mocapfill_gui.gui.window.self_test import SelfTest

        os.environ[dialogs.FAIL_ON_DIALOG] = "1"
        SelfTest(win, args.self_test, args.file, _process_started()).start()
        return app.exec()
    if args.prior:
        win.priors.set_prior(args.prior, check=False, remember=False)
        win.state.prior.pinned = True  # for every take of this session, whatever is remembered
    # the window paints at once; the take (and then the prior) load in the pool with a note over it
    if args.demo:
        win.files.open_demo(background=True)
    elif args.file:
        win.files.open_take(args.file, background=True)
    smoke = os.environ.get("MOCAPFILL_SMOKE_EXIT_MS")
    if smoke:  # packaging and CI check: report what is open, then quit

        def report_and_quit():
            if win.busy.active and time.perf_counter() - started < 120:
                QtCore.QTimer.singleShot(100, report_and_quit)  # still opening: report what it opens
                return
            gaps = len(win.state.session.gaps) if win.state.session else 0
            print(
                f"window: {win.windowTitle()} | gaps: {gaps} | ready after {time.perf_counter() - started:.2f} s",
                flush=True,
            )
            win.close()
            app.quit()

        QtCore.QTimer.singleShot(int(smoke), report_and_quit)
    return app.exec()


def _splash(icon):
    """A small window saying that mocapfill starts, shown before the heavy imports."""
    from PySide6 import QtCore, QtGui, QtWidgets

    pix = QtGui.QPixmap(360, 140)
    pix.fill(QtGui.QColor(32, 34, 41))
    p = QtGui.QPainter(pix)
    QtGui.QIcon(str(icon)).paint(p, QtCore.QRect(20, 30, 80, 80))
    p.setPen(QtGui.QColor(232, 236, 245))
    font = p.font()
    font.setPointSizeF(14)
    font.setBold(True)
    p.setFont(font)
    p.drawText(
        QtCore.QRect(116, 38, 230, 30),
        int(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignVCenter),
        "mocapfill",
    )
    font.setPointSizeF(9)
    font.setBold(False)
    p.setFont(font)
    p.drawText(
        QtCore.QRect(116, 72, 230, 24),
        int(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignVCenter),
        "starting…",
    )
    p.end()
    splash = QtWidgets.QSplashScreen(pix)
    splash.show()
    QtWidgets.QApplication.processEvents()
    return splash


def _process_started() -> float:
    """When this process started (a bundle's start-up time includes unpacking and imports)."""
    import psutil

    return psutil.Process().create_time()


def _install_desktop() -> int:
    from mocapfill_gui import desktop

    if not sys.platform.startswith("linux"):
        print("mocapfill-gui: --install-desktop is for Linux desktops (freedesktop); see packaging/README.md")
        return 1
    for path in desktop.install():
        print(f"installed {path}")
    return 0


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
