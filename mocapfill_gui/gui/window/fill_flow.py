"""Asking for fills and taking their results in.

Results arrive while a fill runs (``auto`` hands over its classic choices first, then each
better fill that its tests find), and each batch that changes the session is one undoable
step. The table marks the gaps a running fill may still change. A gap the technician decided
on meanwhile keeps the decision: later results for it are dropped. Cancel shows at once;
a cancelled fill takes back every candidate it had shown, so the session is as it was.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from dataclasses import replace

from PySide6 import QtGui

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import FillOptions, FillOutcome, GapFill, SkipReason, Unfillable
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.fill_jobs import FillRequest, Prepare
from mocapfill_gui.gui.undo import SessionCommand
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.prior_choice import PriorChoice
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import ACCEPTED, SetCandidates, TakeBack, snapshot
from mocapfill_gui.review.store import ReviewStore

log = logging.getLogger(__name__)


def _prewrite(store: ReviewStore) -> Prepare:
    """Write each new candidate's values from the fill's worker thread (the GUI thread's
    autosave then only rewrites the small JSON); returns their candidate ids."""
    return lambda outs: {o.gap: store.prewrite(o) for o in outs if isinstance(o, GapFill)}


def failures(outcomes: list[FillOutcome]) -> dict[str, str]:
    """The methods auto tried that failed on the take, with their words ("failed: no database
    pose ..."), as its fills record them: the technician hears of it, not only the log."""
    out: dict[str, str] = {}
    for o in outcomes:
        if isinstance(o, GapFill) and o.auto is not None:
            for skip in o.auto.not_tested:
                if skip.reason is SkipReason.FAILED:
                    out.setdefault(skip.method, skip.words)
    return out


class FillFlow(Part):
    def __init__(self, win: Shell, review: Review, priors: PriorChoice) -> None:
        super().__init__(win)
        self.review, self.priors = review, priors

    def request_fill(self, gaps: list[Gap], options: FillOptions | None = None) -> FillRequest | None:
        st, win = self.state, self.win
        if st.take is None or st.session is None or not gaps:
            self.say("nothing to fill: select a gap first", 4000)
            return None
        if self.refuse_if_read_only():
            return None
        options = options or win.fill_panel.options(st.prior.paths, st.prior.label_map)
        # neighbour poses are made for the gap on screen (view3d.set_trace), never held for every fill
        options = replace(options, pose_later=options.neighbour_poses)
        store = st.store
        before = snapshot(st.session, gaps)
        req = win.fills.submit(
            st.fill_context(),
            gaps,
            options,
            after=_prewrite(store) if store is not None else None,
            session=st.session,
            writes=store,
        )
        req.before = before
        self._show_refining()
        return req

    # -- F, Shift+F, Fill all pending, Fill all again ----------------------------------
    def fill_selected(self) -> FillRequest | None:
        """F: the selected gaps, each with the gaps that vanished together with it."""
        gaps = self.review.target_gaps()
        return self.request_fill(gaps) if self._may_refill(gaps) else None

    def fill_one(self) -> FillRequest | None:
        """Shift+F: the selected gap alone."""
        gaps = self.review.target_gaps(whole_groups=False)
        return self.request_fill(gaps) if self._may_refill(gaps) else None

    def fill_pending(self) -> FillRequest | None:
        """Every gap without a decision that has no candidate yet: a candidate waiting for review
        is not filled again (that is ``fill_all_again``, asked for on purpose)."""
        session = self.state.session
        if session is None:
            return self.request_fill([])
        pending = session.pending()
        todo = [g for g in pending if session.entries[g].candidate is None]
        if pending and not todo:
            self.say(f"all {len(pending)} pending gaps have a candidate; Fill all again refills them", 6000)
            return None
        return self._fill_all(todo)

    def fill_all_again(self) -> FillRequest | None:
        """Every gap without a decision, waiting candidates refilled (the one they had stays as B)."""
        session = self.state.session
        return self._fill_all(session.pending() if session is not None else [])

    def _fill_all(self, gaps: list[Gap]) -> FillRequest | None:
        """``gaps`` up to the Fill dock's "Fill gaps up to" length; the longer ones are left alone."""
        longest = self.win.fill_panel.max_gap_frames()
        if longest is None or not gaps:
            return self.request_fill(gaps)
        todo = [g for g in gaps if g.frames <= longest]
        n = len(gaps) - len(todo)
        if not todo:
            self.say(f"all {n} gaps are longer than {longest} frames (Fill gaps up to): none filled", 6000)
            return None
        req = self.request_fill(todo)
        if req is not None and n:
            req.left_alone = f"{n} gap{'s' if n != 1 else ''} longer than {longest} frames left alone"
        return req

    def _may_refill(self, gaps: list[Gap]) -> bool:
        """Filling accepted gaps turns their fills back into candidates: asked first, with how many."""
        s = self.state.session
        n = sum(s.state(g) == ACCEPTED for g in gaps) if s is not None else 0
        if not n or self.state.read_only:
            return True  # nothing to lose (a read-only window refuses the fill itself)
        fills = f"{n} accepted fill{'s' if n != 1 else ''}"
        return dialogs.ask(
            self.win,
            "Fill accepted gaps again?",
            f"{fills} would return to candidates, to be reviewed again (the accepted one stays as B).\n\nFill anyway?",
        )

    def _show_refining(self) -> None:
        busy: set[Gap] = set()
        for job, req in self.win.fills.running.values():
            if req.session is self.state.session and not job.stop.is_set():
                busy |= req.refining
        self.win.table.set_refining(busy)

    def _take_in(self, req: FillRequest, outcomes: list[FillOutcome]) -> int:
        """Put a request's new candidates into the session as one undoable step; returns how many."""
        s = self.state.session
        if s is None:
            return 0
        fills: list[GapFill] = []
        for o in outcomes:
            if not isinstance(o, GapFill) or o.gap not in s.entries or req.shown.get(o.gap) is o:
                continue
            e = s.entries[o.gap]
            shown = req.shown.get(o.gap)
            if shown is not None and (e.candidate is not shown or e.decision is not None):
                continue  # decided on (or refilled) while this fill ran: the technician's word stands
            fills.append(o)
        if not fills:
            return 0
        refine = any(f.gap in req.shown for f in fills)
        methods = ", ".join(sorted({f.method for f in fills}))
        n = len(fills)
        verb = "Refine" if refine else "Fill"
        # a result replacing this request's own earlier one keeps the candidate from before the
        # request as the one to compare with (B), not the first draft
        cmd = SetCandidates(
            s,
            fills,
            text=f"{verb} {n} gap{'s' if n != 1 else ''} ({methods})",
            ids=req.prepared,
            keep_previous={f.gap for f in fills if f.gap in req.shown},
            request=provenance.from_options(req.options),  # what the technician asked for
        )
        wrapped = SessionCommand(s, cmd, self.review.show_undone)
        self.win.undo_stack.push(wrapped)
        req.pushed.append(wrapped)
        req.pushed_fills += n
        for f in fills:
            req.shown[f.gap] = f
        if req.first_shown is None:
            req.first_shown = time.perf_counter() - req.started
        return n

    def partial(self, req: FillRequest, outcomes: list[FillOutcome], settled: list[Gap]) -> None:
        if self.state.session is None or req.session is not self.state.session:
            return
        self._take_in(req, outcomes)
        req.refining -= set(settled)
        self._show_refining()
        new = {m: w for m, w in failures(outcomes).items() if m not in req.failures}
        if new:  # said at once, while auto goes on with the other methods
            req.failures.update(new)
            words = "; ".join(f"{m} {w}" for m, w in new.items())
            self.say(f"{words}; {req.options.method} goes on with the other methods", 10000)

    def finished(self, req: FillRequest, outcomes: list[FillOutcome]) -> None:
        session = self.state.session
        if session is None or req.session is not session:
            return  # the take was closed or replaced while the fill ran
        self._take_in(req, outcomes)
        req.refining = set()
        self._show_refining()
        fills = [o for o in outcomes if isinstance(o, GapFill)]
        failed = [o for o in outcomes if isinstance(o, Unfillable)]
        if failed:
            session.note_unfillable(failed)
        secs = time.perf_counter() - req.started
        msg = f"{req.options.method}: filled {len(fills)} of {len(outcomes)} gaps in {secs:.1f} s"
        if req.options.method == "auto" and fills:  # what auto chose, e.g. "rigid 17, prior 10"
            chosen = Counter(f.ref.chosen for f in fills)
            msg += " (" + ", ".join(f"{m} {n}" for m, n in chosen.most_common()) + ")"
        req.failures.update(failures(outcomes))
        if req.failures:
            msg += "; " + "; ".join(f"{m} {w}" for m, w in req.failures.items())
        if req.left_alone:
            msg += f"; {req.left_alone}"
        self.say(msg, 8000)
        if failed and not fills:
            reasons = "\n".join(
                f"- {session.label(u.gap)} {session.frames_text(u.gap)}: {u.reason}" for u in failed[:12]
            )
            dialogs.message(
                self.win,
                "warning",
                "Nothing filled",
                f"The {req.options.method} fill left every gap unfilled:\n{reasons}",
            )
        self.win.fill_done.emit(outcomes)

    def failed(self, req: FillRequest, message: str) -> None:
        log.error("%s fill of %d gaps failed: %s", req.options.method, len(req.gaps), message)
        if self.state.session is not None and req.session is self.state.session:
            self._take_back(req)
        dialogs.message(
            self.win,
            "error",
            "Fill failed",
            f"The {req.options.method} fill of {len(req.gaps)} gap(s) failed:\n\n{message}",
        )
        self.win.fill_done.emit([])

    def cancelled(self, req: FillRequest) -> None:
        if req.cancel_asked is not None:
            self.state.last_cancel_s = time.perf_counter() - req.cancel_asked
        taken = 0
        if self.state.session is not None and req.session is self.state.session:
            taken = self._take_back(req)
        self._show_refining()
        extra = f"; the {taken} candidate(s) it had shown were taken back" if taken else ""
        self.say(f"fill cancelled{extra}", 6000)
        self.win.fill_cancelled.emit(req)

    def _take_back(self, req: FillRequest) -> int:
        """Undo what a cancelled or failed request had put into the session.

        When its steps are the newest on the undo stack they are undone and dropped, so
        session and history are as before it ran; otherwise (the technician worked on
        meanwhile) one undoable step puts back the gaps that still hold its candidates."""
        s = self.state.session
        if not req.pushed or s is None:
            return 0
        stack, n = self.win.undo_stack, len(req.pushed)
        top = [stack.command(i) for i in range(stack.index() - n, stack.index())] if stack.index() >= n else []
        taken = req.pushed_fills
        if top == req.pushed and stack.index() == stack.count():
            stack.setIndex(stack.index() - n)
            _drop_redo(stack)
        else:
            mine = {
                g: req.before[g]
                for g, f in req.shown.items()
                if g in req.before and s.entries[g].candidate is f and s.entries[g].decision is None
            }
            if not mine:
                return 0
            stack.push(SessionCommand(s, TakeBack(s, mine), self.review.show_undone))
            taken = len(mine)
        req.pushed, req.pushed_fills = [], 0
        return taken

    def cancel_work(self) -> None:
        """The Cancel button: says so at once; running fills and a prior database build stop."""
        now = time.perf_counter()
        fills = self.win.fills
        if fills.busy:
            self.win.fill_panel.show_cancelling()
        for _job, req in fills.running.values():
            if req.cancel_asked is None:
                req.cancel_asked = now
        fills.cancel_all()
        self.priors.cancel_build()


def _drop_redo(stack: QtGui.QUndoStack) -> None:
    """Forget the undone steps above the stack's index (a cancelled fill's), as if never done."""

    class _Nothing(QtGui.QUndoCommand):
        def redo(self) -> None:
            self.setObsolete(True)  # pushing it clears the redo steps; being obsolete, it is not kept

    stack.push(_Nothing("nothing"))
