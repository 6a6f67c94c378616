"""Choosing, checking, building and remembering the prior (a main-window mixin).

A prior that cannot serve the open take is one line in the status bar and the fill panel,
never a dialog. Priors are remembered per marker set (``prior_memory``) and, once chosen
for a take (the Prior database dialog, a build, ``--prior`` on the command line), with that
take's review, which comes first when the take opens again; a take without one is offered a
prior built from its folder.
"""

from __future__ import annotations

from pathlib import Path

from mocapfill_gui.engine import FillOptions, relabel, split_by_subject
from mocapfill_gui.engine.prior import MarkerSetMismatch, PriorError, resolve_prior, usable_labels
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.window.prior_memory import PriorMemory
from mocapfill_gui.gui.workers import BackgroundCall

C3D_FILTER = "C3D files (*.c3d *.C3D);;All files (*)"
DB_FOLDER, C3D_TAKES, OWN_ONLY = "Database folder…", "C3D takes…", "Own take only"


class PriorChoice:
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
        """Which prior serves the take just opened, first that applies:

        1. a ``--prior`` given on the command line (for every take of this session), which is
           then recorded with the take, so the next start without it brings it back;
        2. the prior chosen for this take before (kept with its review), while its files are there;
        3. the prior remembered for the take's marker set (``prior_memory``);
        4. none: the fill panel says so, and offers to build one from the take's folder.
        """
        memory = PriorMemory(self.settings)
        labels = usable_labels(take.positions, list(take.canonical))
        if getattr(self, "prior_pinned", False) and self.prior:  # given on the command line
            self._record_prior_with_take()
            return
        chosen = self.session.prior_choice if self.session is not None else None
        gone = ""
        if chosen is not None:
            paths = list(chosen["paths"])
            missing = [p for p in paths if not Path(p).exists()]
            if not missing:
                self.label_map = tuple(tuple(p) for p in chosen.get("label_map") or [])
                self.set_prior(paths or None, check=False, remember=False)
                if not paths:
                    self.fill_panel.set_prior_note("the take's own frames only, as chosen for this take")
                return
            gone = f"the prior chosen for this take, {Path(missing[0]).name}, is not there any more"
        best = memory.best_for(labels)
        if best is not None:
            self.label_map = tuple(tuple(p) for p in best.get("label_map") or [])
            self.set_prior(best["paths"], check=False, remember=False)
            if gone:
                self._say_prior(f"{gone}; using {Path(best['paths'][0]).name}, remembered for this marker set")
            return
        if gone:
            if self.prior:
                self.set_prior(None, check=False, remember=False)
            self._offer_prior_from_folder(f"{gone}; fills use the take's own frames")
            self.statusBar().showMessage(gone, 15000)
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

    def _say_prior(self, line: str) -> None:
        self.statusBar().showMessage(line, 15000)
        self.fill_panel.set_prior_note(line)

    def _record_prior_with_take(self) -> None:
        """Keep the prior in use with the open take's review ([] when it is the take's own frames)."""
        if self.session is None or self.demo or getattr(self, "_prior_is_demo", False) or self.read_only:
            return
        self.session.set_prior_choice(list(self.prior or []), self.label_map)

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
        from mocapfill_gui.gui.panels.label_map_dialog import LabelMapDialog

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
        if self.session is not None and self.session.prior_choice is not None:
            self._record_prior_with_take()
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
            self._record_prior_with_take()  # chosen for this take: it comes back with it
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
        self.busy.start("prior", f"Reading the prior {Path(paths[0]).name}" + (" …" if len(paths) > 1 else ""))
        take = self.take

        def ok(db):
            if self._prior_check is call:
                self.busy.stop("prior")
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
            if self._prior_check is call:
                self.busy.stop("prior")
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
        folder = self.start_folder("paths/prior")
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
        folder = self.start_folder("paths/prior")
        sources = dialogs.choose_open_files(self, "Takes for the new prior database", folder, C3D_FILTER)
        if not sources:
            return
        from mocapfill_gui.core.paths import data_dir
        from mocapfill_gui.review.store import may_write

        here = Path(sources[0]).parent
        base = here if may_write(here) else data_dir() / "priors"
        out = dialogs.choose_save_file(self, "Save the prior database as (a new folder)", str(base / "prior_db"), "")
        if out:
            self.build_prior(sources, out)

    def build_prior(self, sources: list[str], out: str, reference=None) -> BackgroundCall:
        """``reference``: a take whose marker set the database takes (else the first source's)."""
        from mocapfill_gui.engine.prior import build_database, reference_layout, save_database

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
