"""Asking for fills and taking their results in (a main-window mixin).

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

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import FillContext, GapFill, Unfillable
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.undo import SessionCommand
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import SetCandidates, TakeBack, snapshot

log = logging.getLogger(__name__)


class FillFlow:
    def request_fill(self, gaps: list[Gap], options=None):
        if self.take is None or not gaps:
            self.statusBar().showMessage("nothing to fill: select a gap first", 4000)
            return None
        if self.refuse_if_read_only():
            return None
        options = options or self.fill_panel.options(self.prior, self.label_map)
        store = self.store
        prewrite = (lambda outs: {o.gap: store.prewrite(o) for o in outs if isinstance(o, GapFill)}) if store else None
        before = snapshot(self.session, gaps)
        req = self.fills.submit(self.fill_context(), gaps, options, after=prewrite, session=self.session)
        req.before = before
        self._show_refining()
        return req

    def fill_context(self) -> FillContext:
        """The open take as the engine sees it (units resolved once per take)."""
        if self._ctx is None or self._ctx.source_path != str(self.take.path):
            self._ctx = FillContext.from_take(self.take)
        return self._ctx

    def _show_refining(self) -> None:
        busy: set[Gap] = set()
        for _job, req in self.fills.running.values():
            if req.session is self.session and not _job.stop.is_set():
                busy |= req.refining
        self.table.set_refining(busy)

    def _take_in(self, req, outcomes) -> int:
        """Put a request's new candidates into the session as one undoable step; returns how many."""
        s = self.session
        fills = []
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
        wrapped = SessionCommand(s, cmd, self._show_undone)
        self.undo_stack.push(wrapped)
        req.pushed.append(wrapped)
        for f in fills:
            req.shown[f.gap] = f
        if req.first_shown is None:
            req.first_shown = time.perf_counter() - req.started
        return n

    def _fill_partial(self, req, outcomes, settled) -> None:
        if self.session is None or req.session is not self.session:
            return
        self._take_in(req, outcomes)
        req.refining -= set(settled)
        self._show_refining()

    def _fill_finished(self, req, outcomes) -> None:
        if self.session is None or req.session is not self.session:
            return  # the take was closed or replaced while the fill ran
        self._take_in(req, outcomes)
        req.refining = set()
        self._show_refining()
        fills = [o for o in outcomes if isinstance(o, GapFill)]
        failed = [o for o in outcomes if isinstance(o, Unfillable)]
        if failed:
            self.session.note_unfillable(failed)
        secs = time.perf_counter() - req.started
        msg = f"{req.options.method}: filled {len(fills)} of {len(outcomes)} gaps in {secs:.1f} s"
        if req.options.method == "auto" and fills:  # what auto chose, e.g. "rigid 17, prior 10"
            chosen = Counter(f.ref.chosen for f in fills)
            msg += " (" + ", ".join(f"{m} {n}" for m, n in chosen.most_common()) + ")"
        self.statusBar().showMessage(msg, 8000)
        if failed and not fills:
            reasons = "\n".join(
                f"- {self.session.label(u.gap)} {self.session.frames_text(u.gap)}: {u.reason}" for u in failed[:12]
            )
            dialogs.message(
                self, "warning", "Nothing filled", f"The {req.options.method} fill left every gap unfilled:\n{reasons}"
            )
        self.fill_done.emit(outcomes)

    def _fill_failed(self, req, message: str) -> None:
        log.error("%s fill of %d gaps failed: %s", req.options.method, len(req.gaps), message)
        if self.session is not None and req.session is self.session:
            self._take_back(req)
        dialogs.message(
            self,
            "error",
            "Fill failed",
            f"The {req.options.method} fill of {len(req.gaps)} gap(s) failed:\n\n{message}",
        )
        self.fill_done.emit([])

    def _fill_cancelled(self, req) -> None:
        if req.cancel_asked is not None:
            self.last_cancel_s = time.perf_counter() - req.cancel_asked
        taken = 0
        if self.session is not None and req.session is self.session:
            taken = self._take_back(req)
        self._show_refining()
        extra = f"; the {taken} candidate(s) it had shown were taken back" if taken else ""
        self.statusBar().showMessage(f"fill cancelled{extra}", 6000)
        self.fill_cancelled.emit(req)

    def _take_back(self, req) -> int:
        """Undo what a cancelled or failed request had put into the session.

        When its steps are the newest on the undo stack they are undone and dropped, so
        session and history are as before it ran; otherwise (the technician worked on
        meanwhile) one undoable step puts back the gaps that still hold its candidates."""
        if not req.pushed:
            return 0
        stack, n = self.undo_stack, len(req.pushed)
        top = [stack.command(i) for i in range(stack.index() - n, stack.index())] if stack.index() >= n else []
        taken = sum(len(c.cmd.fills) for c in req.pushed)
        if top == req.pushed and stack.index() == stack.count():
            stack.setIndex(stack.index() - n)
            _drop_redo(stack)
        else:
            s = self.session
            mine = {
                g: req.before[g]
                for g, f in req.shown.items()
                if g in req.before and s.entries[g].candidate is f and s.entries[g].decision is None
            }
            if not mine:
                return 0
            self.undo_stack.push(SessionCommand(s, TakeBack(s, mine), self._show_undone))
            taken = len(mine)
        req.pushed = []
        return taken

    def cancel_work(self) -> None:
        """The Cancel button: says so at once; running fills and a prior database build stop."""
        now = time.perf_counter()
        if self.fills.busy:
            self.fill_panel.show_cancelling()
        for _job, req in self.fills.running.values():
            if req.cancel_asked is None:
                req.cancel_asked = now
        self.fills.cancel_all()
        build = getattr(self, "_prior_build", None)
        if build is not None:
            build.cancel()


def _drop_redo(stack) -> None:
    """Forget the undone steps above the stack's index (a cancelled fill's), as if never done."""
    from PySide6 import QtGui

    class _Nothing(QtGui.QUndoCommand):
        def redo(self) -> None:
            self.setObsolete(True)  # pushing it clears the redo steps; being obsolete, it is not kept

    stack.push(_Nothing("nothing"))
