"""Fill requests in the background: one job per request, partial results gathered into a few
undoable steps a second, and a newer request for the same gaps cancelling the older one."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from PySide6 import QtCore

from mocapfill_gui import engine
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import Cancelled, FillContext, FillOptions, FillOutcome, GapFill, fill_gaps
from mocapfill_gui.gui.workers import BackgroundCall, Job, JobSignals, WorkerGroup
from mocapfill_gui.review.session import ReviewSession

if TYPE_CHECKING:
    from mocapfill_gui.gui.undo import SessionCommand
    from mocapfill_gui.review.session import _Snapshot

PARTIAL_GATHER_MS = 150
Prepare = Callable[[list[FillOutcome]], dict[Gap, str]]  # runs in the worker: e.g. the autosave's prewrite
Gathered = tuple[list[FillOutcome], list[Gap], dict[Gap, str]]  # outcomes, settled gaps, candidate ids


class FillRequest:
    """One fill request as the GUI sees it; the result arrives through the controller."""

    def __init__(self, job_id: int, gaps: list[Gap], options: FillOptions, session: ReviewSession | None = None):
        self.job_id = job_id
        self.gaps = gaps
        self.options = options
        self.session = session  # the review it was asked for: a result for a take closed meanwhile is dropped
        self.started = time.perf_counter()
        self.prepared: dict[Gap, str] | None = None  # what ``after`` returned in the worker (candidate ids)
        self.refining: set[Gap] = set(gaps)  # gaps whose result may still change
        self.shown: dict[Gap, GapFill] = {}  # the outcome last put into the session per gap
        self.pushed: list[SessionCommand] = []  # undo commands this request pushed (taken back if it is cancelled)
        self.pushed_fills = 0  # candidates those commands put in
        self.before: dict[Gap, _Snapshot] = {}  # the session's entries for ``gaps`` when it was asked for
        self.first_shown: float | None = None  # seconds from the request to its first candidate
        self.first_partial = True  # no partial result handed on yet
        self.cancel_asked: float | None = None  # perf_counter() when Cancel was pressed
        self.left_alone = ""  # what a fill-all left out, longer than the Fill dock's limit, in words
        self.failures: dict[str, str] = {}  # methods that failed on the take (auto), as said in the status line


class FillController(QtCore.QObject):
    """Starts fills; a newer request touching the same gaps cancels the older one."""

    progress = QtCore.Signal(float, str)
    partial = QtCore.Signal(object, object, object)  # FillRequest, outcomes, settled gaps (coalesced)
    finished = QtCore.Signal(object, object)  # FillRequest, list[FillOutcome]
    failed = QtCore.Signal(object, str)
    cancelled = QtCore.Signal(object)
    busy_changed = QtCore.Signal(bool)

    def __init__(self, group: WorkerGroup, parent: QtCore.QObject | None = None):
        super().__init__(parent)
        self.group = group
        self.signals = JobSignals(self)
        self.signals.progress.connect(self._on_progress)
        self.signals.partial.connect(self._on_partial)
        self.signals.finished.connect(self._on_finished)
        self.signals.failed.connect(self._on_failed)
        self.signals.cancelled.connect(self._on_cancelled)
        self._next = 1
        self.running: dict[int, tuple[Job, FillRequest]] = {}
        # partial results are gathered for a moment, so a run that hands over a unit every few
        # milliseconds becomes a few undo steps a second, not hundreds
        self._pending: dict[int, Gathered] = {}
        self._flush = QtCore.QTimer(self)
        self._flush.setSingleShot(True)
        self._flush.setInterval(PARTIAL_GATHER_MS)
        self._flush.timeout.connect(self.flush_partial)

    @property
    def busy(self) -> bool:
        return bool(self.running)

    def submit(
        self,
        ctx: FillContext,
        gaps: list[Gap],
        options: FillOptions,
        after: Prepare | None = None,
        session: ReviewSession | None = None,
        writes: object = None,
    ) -> FillRequest:
        """``after(outcomes)`` runs in the worker too (e.g. writing the values to the
        autosave); its result arrives as ``request.prepared``. ``writes``: what ``after``
        writes into (the review store), kept open until the job has ended."""
        wanted = set(gaps)
        for job, req in list(self.running.values()):
            if wanted & set(req.gaps):
                job.cancel()
        job_id, self._next = self._next, self._next + 1
        req = FillRequest(job_id, list(gaps), options, session)
        # id(outcome) -> (outcome, what ``after`` made of it), so nothing is written twice
        prepared: dict[int, tuple[FillOutcome, str | None]] = {}
        box: list[Job] = []

        def prepare(outcomes: Sequence[FillOutcome]) -> dict[Gap, str]:
            todo = [o for o in outcomes if id(o) not in prepared]
            if after is not None and todo:
                made = after(todo) or {}
                for o in todo:
                    prepared[id(o)] = (o, made.get(o.gap))
            ids = {o.gap: prepared[id(o)][1] for o in outcomes if id(o) in prepared}
            return {g: cid for g, cid in ids.items() if cid}

        def partial(outcomes: Sequence[FillOutcome], settled: Sequence[Gap]) -> None:
            if not box[0].stop.is_set():
                box[0].emit_partial((list(outcomes), list(settled), prepare(outcomes)))

        def work(progress, cancel):
            outcomes = fill_gaps(ctx, list(gaps), options, progress, cancel, partial)
            if cancel():
                raise Cancelled()
            return outcomes, prepare(outcomes)

        job = Job(job_id, work, self.signals)
        box.append(job)
        self.running[job_id] = (job, req)
        self.busy_changed.emit(True)
        self.group.start(job, writes=writes)
        return req

    def load_methods(self) -> None:
        """Import every fill method's code in the pool now, while the technician looks at the take.

        The first fill of a session paid it otherwise (0.2-0.5 s of numpy, scipy and the prior's
        modules, benchmarks/README.md "Responsiveness"); a fill started meanwhile waits for the
        imports under way instead of repeating them."""
        if not engine.all_loaded():
            BackgroundCall(lambda progress, cancel: engine.load_all(), self.group, self).start()

    def cancel_all(self) -> None:
        for job, _ in self.running.values():
            job.cancel()

    def _take(self, job_id: int) -> FillRequest | None:
        item = self.running.pop(job_id, None)
        if not self.running:
            self.busy_changed.emit(False)
        return item[1] if item else None

    def _current(self, job_id: int) -> bool:
        item = self.running.get(job_id)
        return item is not None and not item[0].stop.is_set()

    def _on_progress(self, job_id: int, fraction: float, message: str) -> None:
        if self._current(job_id):
            self.progress.emit(fraction, message)

    def _on_partial(self, job_id: int, payload: Gathered) -> None:
        if not self._current(job_id):
            return
        outcomes, settled, ids = payload
        got = self._pending.setdefault(job_id, ([], [], {}))
        got[0].extend(outcomes)
        got[1].extend(settled)
        got[2].update(ids)
        if self.running[job_id][1].first_partial:  # the first results go on at once
            self.running[job_id][1].first_partial = False
            self.flush_partial()
        elif not self._flush.isActive():
            self._flush.start()

    def flush_partial(self) -> None:
        """Hand the gathered partial results on (also done before a job's end is reported)."""
        pending, self._pending = self._pending, {}
        for job_id, (outcomes, settled, ids) in pending.items():
            item = self.running.get(job_id)
            if item is None or item[0].stop.is_set():
                continue
            req = item[1]
            req.prepared = {**(req.prepared or {}), **ids}
            self.partial.emit(req, outcomes, settled)

    def _on_finished(self, job_id: int, result: tuple[list[FillOutcome], dict[Gap, str]]) -> None:
        self.flush_partial()
        stale = not self._current(job_id)
        req = self._take(job_id)
        if req is None:
            return
        outcomes, req.prepared = result
        if stale:  # superseded by a newer request while it was finishing
            self.cancelled.emit(req)
        else:
            self.finished.emit(req, outcomes)

    def _on_failed(self, job_id: int, message: str) -> None:
        self._pending.pop(job_id, None)
        stale = not self._current(job_id)
        req = self._take(job_id)
        if req is None:
            return
        if stale:
            self.cancelled.emit(req)
        else:
            self.failed.emit(req, message)

    def _on_cancelled(self, job_id: int) -> None:
        self._pending.pop(job_id, None)
        req = self._take(job_id)
        if req is not None:
            self.cancelled.emit(req)
