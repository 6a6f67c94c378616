"""Opening takes, choosing or building a prior, the demo, and export (a main-window mixin).

Every failure is a message box saying what and why; the window and the session that was
open stay as they were. A prior that cannot serve the open take is one line in the status
bar and the fill panel, never a dialog: priors are remembered per marker set
(gui/prior_memory.py), and a take without one is offered a prior built from its folder.
"""

from __future__ import annotations

from pathlib import Path

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import ExportError, TakeError
from mocapfill_gui.engine.api import FillOptions
from mocapfill_gui.engine.label_map import relabel
from mocapfill_gui.engine.prior.database import MarkerSetMismatch, PriorError, usable_labels
from mocapfill_gui.engine.prior.resolve import resolve_prior
from mocapfill_gui.engine.subjects import split_by_subject
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.prior_memory import PriorMemory
from mocapfill_gui.gui.settings import add_recent, recent_files, remove_recent
from mocapfill_gui.gui.workers import BackgroundCall

C3D_FILTER = "C3D files (*.c3d *.C3D);;All files (*)"
TEXT_FILTERS = {"trc": "TRC files for OpenSim (*.trc);;All files (*)", "csv": "CSV files (*.csv);;All files (*)"}
ALL_SUBJECTS = "All subjects (names such as Ben:LWRA)"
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

    def take_marker_labels(self) -> list[str]:
        """The open take's labelled markers, as a database matches them (through the label map)."""
        if self.take is None:
            return []
        ctx = relabel(self.fill_context(), self.label_map)
        return usable_labels(ctx.positions, ctx.labels)

    def _prior_for_take(self, take) -> None:
        """The prior remembered for this take's marker set, else none and a line saying why."""
        memory = PriorMemory(self.settings)
        labels = usable_labels(take.positions, list(take.canonical))
        if getattr(self, "prior_pinned", False) and self.prior:  # given on the command line
            return
        best = memory.best_for(labels)
        if best is not None:
            self.label_map = tuple(tuple(p) for p in best.get("label_map") or [])
            self.set_prior(best["paths"], check=False, remember=False)
            return
        if self.prior and memory.entry(self.prior) is None:
            return  # a prior whose marker set is not known yet: the check says whether it serves
        known = memory.entries()
        recent = memory.entry(self.prior) if self.prior else (known[0] if known else None)
        if self.prior:
            self.set_prior(None, check=False, remember=False)
        if recent is not None:  # say why the prior in use does not come along
            self._prior_unusable(recent["paths"], PriorMemory.mismatch_text(recent, labels))
        else:
            self._offer_prior_from_folder("no prior database for this marker set yet; fills use the take's own frames")

    def _prior_unusable(self, paths: list[str], why: str) -> None:
        name = ", ".join(Path(p).name for p in paths[:2])
        line = f"prior {name} cannot serve this take: {why}"
        self.statusBar().showMessage(line, 15000)
        self._offer_prior_from_folder(line)

    def _folder_takes(self) -> list[Path]:
        if self.take is None:
            return []
        here = self.take.path.resolve()
        found = sorted(q for q in self.take.path.parent.glob("*") if q.suffix.lower() == ".c3d" and q.is_file())
        return [q for q in found if q.resolve() != here]

    def _offer_prior_from_folder(self, line: str) -> None:
        n = len(self._folder_takes())
        offer = f"Build a prior from this take's folder ({n} takes)…" if n else ""
        self.fill_panel.set_prior_note(line, offer)

    def build_prior_here(self) -> BackgroundCall | None:
        """Build a prior database from the other takes in the open take's folder."""
        sources = [str(q) for q in self._folder_takes()]
        if not sources:
            self.statusBar().showMessage("no other C3D takes in this take's folder", 6000)
            return None
        from mocapfill_gui.core.paths import data_dir
        from mocapfill_gui.review.store import may_write

        folder = self.take.path.parent
        base = folder if may_write(folder) else data_dir() / "priors"
        suggestion = str(base / f"{folder.name or 'takes'}_prior")
        out = dialogs.choose_save_file(self, "Save the prior database as (a new folder)", suggestion, "")
        if not out:
            return None
        return self.build_prior(sources, out, reference=self.take.path)

    def edit_label_map(self) -> bool:
        """The label map dialog; the map applies to the prior fill (and its check)."""
        from mocapfill_gui.gui.label_map_dialog import LabelMapDialog

        if self.take is None:
            return False
        entry = PriorMemory(self.settings).entry(self.prior) if self.prior else None
        db_labels = self._prior_labels or (entry or {}).get("labels") or []
        dlg = LabelMapDialog(list(self.take.canonical), db_labels, self.label_map, str(self.take.path.parent), self)
        if not dialogs.run_dialog(dlg):
            return False
        self.set_label_map(dlg.pairs())
        return True

    def set_label_map(self, pairs) -> None:
        self.label_map = tuple(tuple(p) for p in pairs)
        self.statusBar().showMessage(f"label map: {len(self.label_map)} labels mapped", 6000)
        if self.prior:
            self._check_prior(self.prior)
        elif self._last_prior_tried:
            self.set_prior(self._last_prior_tried)

    def set_prior(self, prior, check: bool = True, remember: bool = True) -> None:
        """``remember``: keep the choice for the next start (not for the demo's own prior,
        nor when a prior is dropped because it cannot serve one take)."""
        self.prior = list(prior) if prior else None
        self._prior_is_demo = False
        if self.prior:
            self._last_prior_tried = list(self.prior)
            self.fill_panel.set_prior_note("")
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
        ctx = relabel(self.fill_context(), self.label_map)
        opts = FillOptions(method="prior", self_prior=False)
        label_map, demo = self.label_map, getattr(self, "_prior_is_demo", False)

        def check(progress, cancel):
            """The database if it serves any actor of the take (each is matched on their own)."""
            answer: MarkerSetMismatch | PriorError | None = None
            for part in split_by_subject(ctx):
                try:
                    return resolve_prior(list(paths), part.ctx, opts)
                except MarkerSetMismatch as e:  # an answer, not a failure: said in one line
                    answer = e
                except PriorError as e:  # e.g. a prop among the subjects, with no root to place
                    answer = answer or e
            if isinstance(answer, MarkerSetMismatch) or answer is None:
                return answer
            raise answer

        call = BackgroundCall(check, self)
        self.statusBar().showMessage("reading the prior database…")
        take = self.take

        def ok(db):
            if self.take is not take or self.prior != list(paths):
                return  # the take or the prior changed while this check ran: it answers nothing now
            if isinstance(db, MarkerSetMismatch):
                self._prior_labels = db.db_labels
                if not demo:
                    PriorMemory(self.settings).record(list(paths), db.db_labels, label_map)
                bad(db.problem)
                return
            self._prior_labels = list(db.labels)
            if not demo:
                PriorMemory(self.settings).record(list(paths), list(db.labels), label_map)
            self.fill_panel.set_prior_note("")
            self.statusBar().showMessage(f"prior ready: {len(db.chunks)} takes", 5000)
            self.prior_checked.emit(True)

        def bad(message: str):
            if self.take is not take:
                return
            if self.prior == list(paths):
                self.set_prior(None, check=False, remember=False)
            self._prior_unusable(list(paths), message)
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

    def build_prior(self, sources: list[str], out: str, reference=None) -> BackgroundCall:
        """``reference``: a take whose marker set the database takes (else the first source's)."""
        from mocapfill_gui.engine.prior.database import build_database, reference_layout
        from mocapfill_gui.engine.prior.storage import save_database

        def work(progress, cancel):
            labels, cluster = reference_layout(Path(reference)) if reference is not None else (None, None)
            db = build_database(sources, labels, cluster, progress=progress, cancel=cancel)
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
        from mocapfill_gui.review.store import may_write

        default_dir = Path(str(self.settings.value("paths/export", "")) or self.take.path.parent)
        if not may_write(default_dir):
            default_dir = Path.home()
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
            report = export_text(self.take, fills, out, kind, markers=markers, names=names, overwrite=overwrite)
        except ExportError as e:
            dialogs.message(self, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        left = len(self.session.pending())
        dialogs.message(
            self,
            "info",
            "Exported",
            f"Wrote {report.markers} markers x {report.frames} frames as {kind.upper()} with {report.fills} accepted "
            f"fills ({report.samples} samples) to\n{report.path}"
            + (f"\n\n{left} gaps without a decision, and every rejected one, stay missing." if left else ""),
        )
        self.statusBar().showMessage(f"exported {kind.upper()} to {report.path}", 8000)
        return report
