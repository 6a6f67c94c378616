"""Opening takes, choosing or building a prior, the demo, and export (a main-window mixin).

Every failure is a message box saying what and why; the window and the session that was
open stay as they were.
"""

from __future__ import annotations

from pathlib import Path

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import ExportError, TakeError
from mocapfill_gui.engine.api import FillOptions
from mocapfill_gui.engine.prior.resolve import resolve_prior
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.settings import add_recent, recent_files, remove_recent
from mocapfill_gui.gui.workers import BackgroundCall

C3D_FILTER = "C3D files (*.c3d *.C3D);;All files (*)"
DB_FOLDER, C3D_TAKES, OWN_ONLY = "Database folder…", "C3D takes…", "Own take only"


def _read_take(path):
    """Load the take and its review session (Qt-free; runs in the pool or the GUI thread)."""
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.review.store import open_session

    take = load_take(path)
    return (take, *open_session(take))


class FileActions:
    # -- takes -------------------------------------------------------------------------
    def open_take_dialog(self) -> None:
        folder = str(self.settings.value("paths/open", str(Path.home())))
        path = dialogs.choose_open_file(self, "Open C3D take", folder, C3D_FILTER)
        if path:
            self.settings.setValue("paths/open", str(Path(path).parent))
            self.open_take(Path(path), background=True)

    def open_take(self, path: str | Path, demo: bool = False, background: bool = False):
        """Open a take; ``background`` reads it in the pool (menu, drop, recent files) and
        returns the BackgroundCall, else returns whether it opened. Failures are messages."""
        if not background:
            QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
            try:
                result = _read_take(path)
            except (TakeError, OSError) as e:
                result = e
            finally:
                QtWidgets.QApplication.restoreOverrideCursor()
            return self._take_read(path, result, demo)
        call = BackgroundCall(lambda progress, cancel: _read_take(path), self)
        # only the latest request opens: an earlier, slower read must not replace it afterwards
        call.finished.connect(lambda result: self._take_call is call and self._take_read(path, result, demo))
        call.failed.connect(lambda message: self._take_call is call and self._take_read(path, OSError(message), demo))
        self.statusBar().showMessage(f"opening {Path(path).name}…")
        self._take_call = call
        call.start()
        return call

    def _take_read(self, path, result, demo: bool) -> bool:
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
        if self.prior:
            self._check_prior(self.prior)
        return True

    def refresh_recent_menu(self, items: list[str] | None = None) -> None:
        menu = self.recent_menu
        menu.clear()
        for p in items if items is not None else recent_files(self.settings):
            a = menu.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_take(Path(p), background=True))
        menu.setEnabled(bool(menu.actions()))

    def open_demo(self) -> bool:
        from mocapfill_gui.demo import make_demo

        try:
            files = make_demo()
        except OSError as e:
            dialogs.message(self, "error", "Cannot create the demo", f"The demo files could not be written:\n{e}")
            return False
        if not self.open_take(files.take, demo=True):
            return False
        self.set_prior([str(p) for p in files.prior], check=False, remember=False)
        self._prior_is_demo = True
        self.fill_panel.method.setCurrentText("prior")
        return True

    # -- prior -------------------------------------------------------------------------
    def remembered_prior(self) -> list[str] | None:
        """The prior chosen in an earlier session, if its files are still there."""
        v = self.settings.value("prior/last", [])
        paths = [v] if isinstance(v, str) else list(v or [])
        paths = [p for p in paths if p and Path(p).exists()]
        return paths or None

    def set_prior(self, prior, check: bool = True, remember: bool = True) -> None:
        """``remember``: keep the choice for the next start (not for the demo's own prior,
        nor when a prior is dropped because it cannot serve one take)."""
        self.prior = list(prior) if prior else None
        self._prior_is_demo = False
        if not self.prior:
            self.fill_panel.set_prior_text("prior: take's own frames only")
        else:
            names = ", ".join(Path(p).name for p in self.prior[:3]) + (" …" if len(self.prior) > 3 else "")
            self.fill_panel.set_prior_text(f"prior: {names}")
        if remember:
            self.settings.setValue("prior/last", self.prior or [])
        if check and self.prior:
            self._check_prior(self.prior)

    def _check_prior(self, paths: list[str]) -> None:
        """Read the prior in the background (warms the engine's cache); say so if it cannot serve this take."""
        if self.take is None:
            return
        ctx = self.fill_context()
        opts = FillOptions(method="prior", self_prior=False)
        call = BackgroundCall(lambda progress, cancel: resolve_prior(list(paths), ctx, opts), self)
        self.statusBar().showMessage("reading the prior database…")

        def ok(db):
            self.statusBar().showMessage(f"prior ready: {len(db.chunks)} takes", 5000)
            self.prior_checked.emit(True)

        def bad(message: str):
            if self.prior == list(paths):
                self.set_prior(None, check=False, remember=False)
            dialogs.message(
                self, "error", "Prior cannot be used", f"The prior database cannot fill this take:\n\n{message}"
            )
            self.prior_checked.emit(False)

        call.finished.connect(ok)
        call.failed.connect(bad)
        self._prior_check = call
        call.start()

    def open_prior_dialog(self) -> None:
        folder = str(self.settings.value("paths/prior", str(Path.home())))
        choice = dialogs.choose(
            self,
            "Prior database",
            "Use a saved prior database (a folder with manifest.json), or C3D takes of the same marker set?",
            [DB_FOLDER, C3D_TAKES, OWN_ONLY],
        )
        if choice == DB_FOLDER:
            path = dialogs.choose_folder(self, "Prior database folder", folder)
            paths = [path] if path else []
        elif choice == C3D_TAKES:
            paths = dialogs.choose_open_files(self, "Prior takes", folder, C3D_FILTER)
        elif choice == OWN_ONLY:
            self.set_prior(None)
            return
        else:
            return
        if paths:
            self.settings.setValue("paths/prior", str(Path(paths[0]).parent))
            self.set_prior(paths)

    def build_prior_dialog(self) -> None:
        folder = str(self.settings.value("paths/prior", str(Path.home())))
        sources = dialogs.choose_open_files(self, "Takes for the new prior database", folder, C3D_FILTER)
        if not sources:
            return
        out = dialogs.choose_save_file(
            self, "Save the prior database as (a new folder)", str(Path(folder) / "prior_db"), ""
        )
        if out:
            self.build_prior(sources, out)

    def build_prior(self, sources: list[str], out: str) -> BackgroundCall:
        from mocapfill_gui.engine.prior.database import build_database, save_database

        def work(progress, cancel):
            db = build_database(sources, progress=progress, cancel=cancel)
            return save_database(db, out), db.skipped

        call = BackgroundCall(work, self)
        self.fill_panel.set_busy(True)
        call.progress.connect(self.fill_panel.show_progress)

        def done(result):
            self.fill_panel.set_busy(False)
            db, skipped = result
            note = ("\n\nSkipped:\n" + "\n".join(skipped[:10])) if skipped else ""
            dialogs.message(self, "info", "Prior database built", f"{db.path}: {len(db.chunks)} takes.{note}")
            self.set_prior([str(db.path)])

        def failed(message):
            self.fill_panel.set_busy(False)
            dialogs.message(self, "error", "Cannot build the prior database", message)

        def cancelled():
            self.fill_panel.set_busy(False)
            self.statusBar().showMessage("prior database build cancelled", 6000)

        call.finished.connect(done)
        call.failed.connect(failed)
        call.cancelled.connect(cancelled)
        self._prior_build = call
        call.start()
        return call

    # -- export ------------------------------------------------------------------------
    def export_dialog(self) -> None:
        if self.session is None:
            dialogs.message(self, "info", "Export", "Open a take first.")
            return
        if not self._export_checks():
            return
        from mocapfill_gui.review.store import may_write

        default_dir = Path(str(self.settings.value("paths/export", "")) or self.take.path.parent)
        if not may_write(default_dir):  # also a folder marked read-only that root could write
            default_dir = Path.home()
        suggestion = str(default_dir / f"{self.take.name}_cleaned.c3d")
        path = dialogs.choose_save_file(self, "Export cleaned C3D", suggestion, C3D_FILTER)
        if path:
            self.settings.setValue("paths/export", str(Path(path).parent))
            self.export_to(path, checked=True)

    def _export_checks(self) -> bool:
        accepted = self.session.accepted_fills()
        pending = self.session.pending()
        if not accepted:
            dialogs.message(
                self,
                "info",
                "Nothing to export",
                "No fill has been accepted yet; the exported file would equal the input.",
            )
            return False
        if pending:
            return dialogs.ask(
                self,
                "Gaps without a decision",
                f"{len(pending)} of {len(self.session.gaps)} gaps have no decision yet; they will stay missing "
                f"in the exported file (only the {len(accepted)} accepted fills are written).\n\nExport anyway?",
            )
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
            report = export_take(self.take, self.session.accepted_fills(), out, overwrite=overwrite)
        except ExportError as e:
            QtWidgets.QApplication.restoreOverrideCursor()
            dialogs.message(self, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        QtWidgets.QApplication.restoreOverrideCursor()
        left = len(self.session.pending())
        self.statusBar().showMessage(f"exported {report.gaps} fills to {report.path}", 8000)
        if not notify:
            return report
        dialogs.message(
            self,
            "info",
            "Exported",
            f"Wrote {report.gaps} accepted fills ({report.samples} samples) to\n{report.path}"
            + (f"\n\n{left} gaps without a decision stay missing." if left else ""),
        )
        return report
