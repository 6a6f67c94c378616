"""Opening takes, choosing or building a prior, the demo, and export (a main-window mixin).

Every failure is a message box saying what and why; the window and the session that was
open stay as they were. A prior that cannot serve the open take is one line in the status
bar and the fill panel, never a dialog: priors are remembered per marker set
(``prior_memory``), and a take without one is offered a prior built from its folder.
"""

from __future__ import annotations

from pathlib import Path

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import ExportError, TakeError
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.settings import add_recent, recent_files, remove_recent
from mocapfill_gui.gui.window.prior_choice import C3D_FILTER, PriorChoice
from mocapfill_gui.gui.workers import BackgroundCall
from mocapfill_gui.review.summary import export_question, export_summary

TEXT_FILTERS = {"trc": "TRC files for OpenSim (*.trc);;All files (*)", "csv": "CSV files (*.csv);;All files (*)"}
ALL_SUBJECTS = "All subjects (names such as Ben:LWRA)"


def _read_take(path):
    """Load the take and its review session (Qt-free; runs in the pool or the GUI thread)."""
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.review.store import open_session

    take = load_take(path)
    return (take, *open_session(take))


class FileActions(PriorChoice):
    # -- takes -------------------------------------------------------------------------
    def start_folder(self, key: str) -> str:
        """Where a file dialog starts: the open take's folder, else where the last one of its
        kind ended, else the home folder."""
        if self.take is not None and not self.demo and self.take.path.parent.is_dir():
            return str(self.take.path.parent)
        folder = str(self.settings.value(key, "") or "")
        return folder if folder and Path(folder).is_dir() else str(Path.home())

    def open_take_dialog(self) -> None:
        folder = self.start_folder("paths/open")
        path = dialogs.choose_open_file(self, "Open C3D take", folder, C3D_FILTER)
        if path:
            self.settings.setValue("paths/open", str(Path(path).parent))
            self.open_take(Path(path), background=True)

    def open_take(self, path: str | Path, demo: bool = False, background: bool = False, make=None):
        """Open a take; ``background`` reads it in the pool (start-up, menu, drop, recent files)
        and returns the BackgroundCall, else returns whether it opened. Failures are messages.

        ``make``: run first in the same worker (the demo writes its files), returning the path."""
        if not background:
            QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
            try:
                result = _read_take(path)
            except (TakeError, OSError) as e:
                result = e
            finally:
                QtWidgets.QApplication.restoreOverrideCursor()
            return self._take_read(path, result, demo)

        def work(progress, cancel):
            return _read_take(make() if make is not None else path)

        call = BackgroundCall(work, self)
        # only the latest request opens: an earlier, slower read must not replace it afterwards
        call.finished.connect(lambda result: self._take_call is call and self._take_read(path, result, demo))
        call.failed.connect(lambda message: self._take_call is call and self._take_read(path, OSError(message), demo))
        name = "the demo" if demo else Path(path).name
        self.statusBar().showMessage(f"opening {name}…")
        self.busy.start("take", f"Opening {name}")
        self._take_call = call
        call.start()
        return call

    def _take_read(self, path, result, demo: bool) -> bool:
        self.busy.stop("take")
        if isinstance(result, Exception):
            gone = not Path(path).exists() and str(Path(path)) in recent_files(self.settings)
            if gone:  # a recent file that was moved or deleted leaves the menu
                self.refresh_recent_menu(remove_recent(self.settings, str(Path(path))))
            note = "\n\nIt was removed from the recent files." if gone else ""
            where, why = (result.path, result.problem) if isinstance(result, TakeError) else (path, result)
            dialogs.message(self, "error", "Cannot open take", f"{where}\n\n{why}{note}")
            return False
        take, session, store, restored, problem = result
        self.demo = demo
        if not demo and self.prior is not None and getattr(self, "_prior_is_demo", False):
            self.set_prior(self.remembered_prior(), check=False, remember=False)  # the demo's prior was for the demo
        self.set_take(take, session, store, restored)
        if not demo:
            self._prior_for_take(take)
        self.refresh_recent_menu(add_recent(self.settings, str(take.path)) if not demo else None)
        warnings = list(getattr(take.layout, "warnings", []) or [])
        if warnings:  # e.g. a file cut short: the technician must know frames are missing
            dialogs.message(
                self,
                "warning",
                "Take opened with warnings",
                f"{take.path}\n\n" + "\n\n".join(f"- {w}" for w in warnings),
            )
        if self.read_only:
            dialogs.message(
                self,
                "info",
                "Opened read-only",
                f"{take.path}\n\nis being reviewed by {store.holder.describe()}.\n\n"
                "You see the decisions saved there; fills and decisions are not possible in this window.",
            )
        if problem:
            rest = "Everything else was restored." if restored else "The review starts fresh."
            dialogs.message(self, "warning", "Autosave not fully restored", f"{problem}\n\n{rest}")
        if self.prior and not demo:
            self._check_prior(self.prior)
        return True

    def refresh_recent_menu(self, items: list[str] | None = None) -> None:
        menu = self.recent_menu
        menu.clear()
        for p in items if items is not None else recent_files(self.settings):
            a = menu.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_take(Path(p), background=True))
        menu.setEnabled(bool(menu.actions()))

    def open_demo(self, background: bool = False):
        """The synthetic demo with its own prior; ``background`` (at start-up) writes and reads it
        in the pool, so the window paints at once, and returns the BackgroundCall."""
        from mocapfill_gui.demo import demo_cache_dir, make_demo

        if background:
            made = []

            def make():
                made.append(make_demo())
                return made[0].take

            call = self.open_take(demo_cache_dir() / "demo_walk_wave.c3d", demo=True, background=True, make=make)
            call.finished.connect(lambda _r: made and self.demo and self._demo_prior(made[0]))
            return call
        try:
            files = make_demo()
        except OSError as e:
            dialogs.message(self, "error", "Cannot create the demo", f"The demo files could not be written:\n{e}")
            return False
        if not self.open_take(files.take, demo=True):
            return False
        self._demo_prior(files)
        return True

    def _demo_prior(self, files) -> None:
        self.set_prior([str(p) for p in files.prior], check=False, remember=False)
        self._prior_is_demo = True
        self.fill_panel.method.setCurrentText("prior")

    # -- export ------------------------------------------------------------------------
    def export_dialog(self) -> None:
        if self.session is None:
            dialogs.message(self, "info", "Export", "Open a take first.")
            return
        if not self._export_checks():
            return

        default_dir = self._export_folder()
        suggestion = str(default_dir / f"{self.take.name}_cleaned.c3d")
        path = dialogs.choose_save_file(self, "Export cleaned C3D", suggestion, C3D_FILTER)
        if path:
            self.settings.setValue("paths/export", str(Path(path).parent))
            self.export_to(path, checked=True)

    def _export_folder(self) -> Path:
        """The take's folder when it may be written (a folder marked read-only is not, even for
        root), else the last export folder, else the home folder."""
        from mocapfill_gui.review.store import may_write

        for folder in (self.take.path.parent, Path(str(self.settings.value("paths/export", "")) or Path.home())):
            if str(folder) and may_write(folder):
                return folder
        return Path.home()

    def _export_checks(self) -> bool:
        accepted = self.session.accepted_fills()
        pending = self.session.pending()
        if not accepted and not self.session.edits():
            dialogs.message(
                self,
                "info",
                "Nothing to export",
                "No fill or fix has been accepted yet; the exported file would equal the input.",
            )
            return False
        if pending:
            return dialogs.ask(self, "Gaps without a decision", export_question(self.session))
        return True

    def export_to(self, path: str | Path, checked: bool = False, notify: bool = True):
        """Write the accepted fills to ``path``; returns the ExportReport or None.

        ``notify``: end with a message box (not in an unattended self-test; failures always say so)."""
        from mocapfill_gui.core.export import export_take

        if self.session is None or (not checked and not self._export_checks()):
            return None
        out = Path(path).expanduser().absolute()
        overwrite = False
        if out.exists():
            is_input = out.resolve() == self.take.path.resolve()
            question = (
                f"{out}\n\nis the take you opened. Overwrite the ORIGINAL recording with the cleaned data?"
                if is_input
                else f"{out}\n\nalready exists. Replace it?"
            )
            if not dialogs.ask(self, "Overwrite?", question):
                return None
            overwrite = True
        QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            report = export_take(self.fixed_take(), self.session.accepted_fills(), out, overwrite=overwrite)
        except ExportError as e:
            QtWidgets.QApplication.restoreOverrideCursor()
            dialogs.message(self, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        QtWidgets.QApplication.restoreOverrideCursor()
        self.statusBar().showMessage(f"exported {report.gaps} fills to {report.path}", 8000)
        if not notify:
            return report
        dialogs.message(
            self, "info", "Exported", export_summary(self.session, report.gaps, report.samples, str(report.path))
        )
        return report

    # -- TRC and CSV -------------------------------------------------------------------
    def export_text_dialog(self, kind: str) -> None:
        """File > Export as TRC / CSV: the take with the fills accepted so far."""
        if self.session is None:
            dialogs.message(self, "info", "Export", "Open a take first.")
            return
        subject = None
        names = [s for s in self.take.subject_names if s]
        if self.take.multi_subject:
            choice = dialogs.choose(
                self,
                f"Export as {kind.upper()}",
                "Which actor? An OpenSim model takes one actor, named without the subject prefix.",
                [*names, ALL_SUBJECTS],
            )
            if choice is None:
                return
            subject = None if choice == ALL_SUBJECTS else choice

        default_dir = self._export_folder()
        stem = self.take.name + (f"_{subject}" if subject else "")
        path = dialogs.choose_save_file(
            self, f"Export as {kind.upper()}", str(default_dir / f"{stem}.{kind}"), TEXT_FILTERS[kind]
        )
        if path:
            self.settings.setValue("paths/export", str(Path(path).parent))
            self.export_text_to(path, kind, subject)

    def export_text_to(self, path: str | Path, kind: str, subject: str | None = None):
        """Write TRC or CSV of ``subject``'s markers (None: all) with the accepted fills."""
        from mocapfill_gui.core.export_text import export_text

        out = Path(path).expanduser().absolute()
        overwrite = False
        if out.exists():
            if out.resolve() == self.take.path.resolve():
                dialogs.message(self, "error", "Export", f"{out}\n\nis the take you opened; choose another name.")
                return None
            if not dialogs.ask(self, "Overwrite?", f"{out}\n\nalready exists. Replace it?"):
                return None
            overwrite = True
        markers = names = None
        if subject is not None:
            markers = [i for i, s in enumerate(self.take.subject_of) if s == subject]
            names = [self.take.canonical[i] for i in markers]
        fills = self.session.accepted_fills()
        try:
            report = export_text(self.fixed_take(), fills, out, kind, markers=markers, names=names, overwrite=overwrite)
        except ExportError as e:
            dialogs.message(self, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        what = f"{report.markers} markers x {report.frames} frames as {kind.upper()} with "
        dialogs.message(
            self, "info", "Exported", export_summary(self.session, report.fills, report.samples, str(report.path), what)
        )
        self.statusBar().showMessage(f"exported {kind.upper()} to {report.path}", 8000)
        return report
