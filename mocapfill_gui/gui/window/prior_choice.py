"""Choosing, checking, building and remembering the prior.

A prior that cannot serve the open take is one line in the status bar and the fill panel,
never a dialog. Priors are remembered per marker set (``prior_memory``) and, once chosen
for a take (the Prior database dialog, a build, ``--prior`` on the command line), with that
take's review, which comes first when the take opens again; a take without one is offered a
prior built from its folder.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import FillOptions, relabel, split_by_subject
from mocapfill_gui.engine.prior import MarkerSetMismatch, PriorDatabase, PriorError, resolve_prior, usable_labels
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.prior_memory import PriorMemory
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.state import LabelMap
from mocapfill_gui.gui.workers import BackgroundCall, CallSlot

C3D_FILTER = "C3D files (*.c3d *.C3D);;All files (*)"
DB_FOLDER, C3D_TAKES, OWN_ONLY = "Database folder…", "C3D takes…", "Own take only"


def as_label_map(pairs: Iterable[Sequence[str]]) -> LabelMap:
    return tuple((str(a), str(b)) for a, b in pairs)


class PriorChoice(Part):
    def __init__(self, win: Shell) -> None:
        super().__init__(win)
        self.check = CallSlot()  # reading the prior chosen last: a newer check supersedes it
        self.build = CallSlot()  # building a prior database

    @property
    def memory(self) -> PriorMemory:
        return PriorMemory(self.win.settings)

    def remembered_prior(self) -> list[str] | None:
        """The prior chosen in an earlier session, if its files are still there."""
        paths = [p for p in self.win.settings.get(keys.LAST_PRIOR) if Path(p).exists()]
        return paths or None

    def take_marker_labels(self) -> list[str]:
        """The open take's labelled markers, as a database matches them (through the label map)."""
        if self.state.take is None:
            return []
        ctx = relabel(self.state.fill_context(), self.state.prior.label_map)
        return usable_labels(ctx.positions, ctx.labels)

    def for_take(self, take: Take) -> None:
        """Which prior serves the take just opened, first that applies:

        1. a ``--prior`` given on the command line (for every take of this session), which is
           then recorded with the take, so the next start without it brings it back;
        2. the prior chosen for this take before (kept with its review), while its files are there;
        3. the prior remembered for the take's marker set (``prior_memory``);
        4. none: the fill panel says so, and offers to build one from the take's folder.
        """
        prior, session, panel = self.state.prior, self.state.session, self.win.fill_panel
        memory = self.memory
        labels = usable_labels(take.positions, list(take.canonical))
        if prior.pinned and prior.paths:  # given on the command line
            self._record_with_take()
            return
        chosen = session.prior_choice if session is not None else None
        gone = ""
        if chosen is not None:
            paths = list(chosen["paths"])
            missing = [p for p in paths if not Path(p).exists()]
            if not missing:
                prior.label_map = as_label_map(chosen.get("label_map") or [])
                self.set_prior(paths or None, check=False, remember=False)
                if not paths:
                    panel.set_prior_note("the take's own frames only, as chosen for this take")
                return
            gone = f"the prior chosen for this take, {Path(missing[0]).name}, is not there any more"
        best = memory.best_for(labels)
        if best is not None:
            prior.label_map = as_label_map(best.get("label_map") or [])
            self.set_prior(best["paths"], check=False, remember=False)
            if gone:
                self._say(f"{gone}; using {Path(best['paths'][0]).name}, remembered for this marker set")
            return
        if gone:
            if prior.paths:
                self.set_prior(None, check=False, remember=False)
            self._offer_from_folder(f"{gone}; fills use the take's own frames")
            self.say(gone, 15000)
            return
        if prior.paths and memory.entry(prior.paths) is None:
            return  # a prior whose marker set is not known yet: the check says whether it serves
        known = memory.entries()
        recent = memory.entry(prior.paths) if prior.paths else (known[0] if known else None)
        if prior.paths:
            self.set_prior(None, check=False, remember=False)
        if recent is not None:  # say why the prior in use does not come along
            self._unusable(recent["paths"], PriorMemory.mismatch_text(recent, labels))
        else:
            self._offer_from_folder("no prior database for this marker set yet; fills use the take's own frames")

    def _say(self, line: str) -> None:
        self.say(line, 15000)
        self.win.fill_panel.set_prior_note(line)

    def _record_with_take(self) -> None:
        """Keep the prior in use with the open take's review ([] when it is the take's own frames)."""
        st = self.state
        if st.session is None or st.demo or st.prior.is_demo or st.read_only:
            return
        st.session.set_prior_choice(list(st.prior.paths or []), st.prior.label_map)

    def _unusable(self, paths: list[str], why: str) -> None:
        name = ", ".join(Path(p).name for p in paths[:2])
        line = f"prior {name} cannot serve this take: {why}"
        self.say(line, 15000)
        self._offer_from_folder(line)

    def _folder_takes(self) -> list[Path]:
        take = self.state.take
        if take is None:
            return []
        here = take.path.resolve()
        found = sorted(q for q in take.path.parent.glob("*") if q.suffix.lower() == ".c3d" and q.is_file())
        return [q for q in found if q.resolve() != here]

    def _offer_from_folder(self, line: str) -> None:
        n = len(self._folder_takes())
        offer = f"Build a prior from this take's folder ({n} takes)…" if n else ""
        self.win.fill_panel.set_prior_note(line, offer)

    def build_prior_here(self) -> BackgroundCall | None:
        """Build a prior database from the other takes in the open take's folder."""
        sources = [str(q) for q in self._folder_takes()]
        take = self.state.take
        if not sources or take is None:
            self.say("no other C3D takes in this take's folder", 6000)
            return None
        from mocapfill_gui.core.paths import data_dir
        from mocapfill_gui.review.store import may_write

        folder = take.path.parent
        base = folder if may_write(folder) else data_dir() / "priors"
        suggestion = str(base / f"{folder.name or 'takes'}_prior")
        out = dialogs.choose_save_file(self.win, "Save the prior database as (a new folder)", suggestion, "")
        if not out:
            return None
        return self.build_prior(sources, out, reference=take.path)

    def edit_label_map(self) -> bool:
        """The label map dialog; the map applies to the prior fill (and its check)."""
        from mocapfill_gui.gui.panels.label_map_dialog import LabelMapDialog

        take, prior = self.state.take, self.state.prior
        if take is None:
            return False
        entry = self.memory.entry(prior.paths) if prior.paths else None
        db_labels = prior.db_labels or (entry or {}).get("labels") or []
        folder = str(take.path.parent)
        dlg = LabelMapDialog(list(take.canonical), db_labels, prior.label_map, folder, self.win)
        if not dialogs.run_dialog(dlg):
            return False
        self.set_label_map(dlg.pairs())
        return True

    def set_label_map(self, pairs: Iterable[Sequence[str]]) -> None:
        st, prior = self.state, self.state.prior
        prior.label_map = as_label_map(pairs)
        if st.session is not None and st.session.prior_choice is not None:
            self._record_with_take()
        self.say(f"label map: {len(prior.label_map)} labels mapped", 6000)
        if prior.paths:
            self._check(prior.paths)
        elif prior.last_tried:
            self.set_prior(prior.last_tried)

    def set_prior(self, paths: Sequence[str] | None, check: bool = True, remember: bool = True) -> None:
        """``remember``: keep the choice for the next start (not for the demo's own prior,
        nor when a prior is dropped because it cannot serve one take)."""
        prior, panel = self.state.prior, self.win.fill_panel
        prior.paths = list(paths) if paths else None
        prior.is_demo = False
        if prior.paths:
            prior.last_tried = list(prior.paths)
            panel.set_prior_note("")
            names = ", ".join(Path(p).name for p in prior.paths[:3]) + (" …" if len(prior.paths) > 3 else "")
            panel.set_prior_text(f"prior: {names}")
        else:
            panel.set_prior_text("prior: take's own frames only")
        if remember:
            self.win.settings.set(keys.LAST_PRIOR, prior.paths or [])
            self._record_with_take()  # chosen for this take: it comes back with it
        if check and prior.paths:
            self._check(prior.paths)
        self.win.prior_changed.emit()  # the candidate box compares A's prior with this one

    def check_for_take(self) -> None:
        """The prior in use, read against the take just opened (not the demo's own)."""
        if self.state.prior.paths and not self.state.demo:
            self._check(self.state.prior.paths)

    def _check(self, paths: list[str]) -> None:
        """Read the prior in the background (warms the engine's cache); say so if it cannot serve this take."""
        st, win = self.state, self.win
        take = st.take
        if take is None:
            return
        ctx = relabel(st.fill_context(), st.prior.label_map)
        opts = FillOptions(method="prior", self_prior=False)
        label_map, demo = st.prior.label_map, st.prior.is_demo

        def check(progress, cancel) -> PriorDatabase | MarkerSetMismatch | None:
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

        call = BackgroundCall(check, win.workers, win)
        self.say("reading the prior database…")
        win.busy.start("prior", f"Reading the prior {Path(paths[0]).name}" + (" …" if len(paths) > 1 else ""))

        def ok(db: PriorDatabase | MarkerSetMismatch | None) -> None:
            win.busy.stop("prior")
            if st.take is not take or st.prior.paths != list(paths):
                return  # the take or the prior changed while this check ran: it answers nothing now
            if isinstance(db, MarkerSetMismatch):
                st.prior.db_labels = db.db_labels
                if not demo:
                    self.memory.record(list(paths), db.db_labels, label_map)
                bad(db.problem)
                return
            if db is None:
                return
            st.prior.db_labels = list(db.labels)
            if not demo:
                self.memory.record(list(paths), list(db.labels), label_map)
            win.fill_panel.set_prior_note("")
            self.say(f"prior ready: {len(db.chunks)} takes", 5000)
            win.prior_checked.emit(True)

        def bad(message: str) -> None:
            win.busy.stop("prior")
            if st.take is not take:
                return
            if st.prior.paths == list(paths):
                self.set_prior(None, check=False, remember=False)
            self._unusable(list(paths), message)
            win.prior_checked.emit(False)

        call.finished.connect(ok)
        call.failed.connect(bad)
        self.check.start(call)

    def open_prior_dialog(self) -> None:
        folder = self.start_folder(keys.PRIOR_FOLDER)
        choice = dialogs.choose(
            self.win,
            "Prior database",
            "Use a saved prior database (a folder with manifest.json), or C3D takes of the same marker set?",
            [DB_FOLDER, C3D_TAKES, OWN_ONLY],
        )
        if choice == DB_FOLDER:
            path = dialogs.choose_folder(self.win, "Prior database folder", folder)
            paths = [path] if path else []
        elif choice == C3D_TAKES:
            paths = dialogs.choose_open_files(self.win, "Prior takes", folder, C3D_FILTER)
        elif choice == OWN_ONLY:
            self.set_prior(None)
            return
        else:
            return
        if paths:
            self.win.settings.set(keys.PRIOR_FOLDER, str(Path(paths[0]).parent))
            self.set_prior(paths)

    def build_prior_dialog(self) -> None:
        folder = self.start_folder(keys.PRIOR_FOLDER)
        sources = dialogs.choose_open_files(self.win, "Takes for the new prior database", folder, C3D_FILTER)
        if not sources:
            return
        from mocapfill_gui.core.paths import data_dir
        from mocapfill_gui.review.store import may_write

        here = Path(sources[0]).parent
        base = here if may_write(here) else data_dir() / "priors"
        out = dialogs.choose_save_file(
            self.win, "Save the prior database as (a new folder)", str(base / "prior_db"), ""
        )
        if out:
            self.build_prior(sources, out)

    def build_prior(self, sources: list[str], out: str, reference: str | Path | None = None) -> BackgroundCall:
        """``reference``: a take whose marker set the database takes (else the first source's)."""
        from mocapfill_gui.engine.prior import build_database, reference_layout, save_database

        def work(progress, cancel):
            labels, cluster = reference_layout(Path(reference)) if reference is not None else (None, None)
            db = build_database(sources, labels, cluster, progress=progress, cancel=cancel)
            return save_database(db, out), db.skipped

        win, panel = self.win, self.win.fill_panel
        call = BackgroundCall(work, win.workers, win)
        panel.set_busy(True)
        call.progress.connect(panel.show_progress)

        def done(result: tuple[PriorDatabase, list[str]]) -> None:
            panel.set_busy(False)
            db, skipped = result
            note = ("\n\nSkipped:\n" + "\n".join(skipped[:10])) if skipped else ""
            dialogs.message(win, "info", "Prior database built", f"{db.path}: {len(db.chunks)} takes.{note}")
            self.set_prior([str(db.path)])

        def failed(message: str) -> None:
            panel.set_busy(False)
            dialogs.message(win, "error", "Cannot build the prior database", message)

        def cancelled() -> None:
            panel.set_busy(False)
            self.say("prior database build cancelled", 6000)

        call.finished.connect(done)
        call.failed.connect(failed)
        call.cancelled.connect(cancelled)
        return self.build.start(call)

    def cancel_build(self) -> None:
        self.build.cancel()
