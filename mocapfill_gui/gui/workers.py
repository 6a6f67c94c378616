"""Background work: one QRunnable per request, results back through queued signals.

The engine knows nothing of Qt: it gets a plain ``progress(fraction, message)`` and a
``cancel()`` callable. The worker only emits signals from a ``JobSignals`` holder that lives
in the GUI thread, so every slot runs there (queued connection); no widget is touched from
the worker and nobody polls the event loop.
"""

from __future__ import annotations

import logging
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from PySide6 import QtCore

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import Cancelled, FillContext, FillOptions, fill_gaps

log = logging.getLogger(__name__)
PARTIAL_GATHER_MS = 150
PROGRESS_EVERY_S = 0.1


class JobSignals(QtCore.QObject):
    progress = QtCore.Signal(int, float, str)  # job id, fraction, message
    partial = QtCore.Signal(int, object)  # job id, results before the end (fills: outcomes, settled, ids)
    finished = QtCore.Signal(int, object)  # job id, result
    failed = QtCore.Signal(int, str)  # job id, message for the technician
    cancelled = QtCore.Signal(int)


class Job(QtCore.QRunnable):
    """Runs ``fn(progress, cancel)`` in the pool; exceptions become ``failed``."""

    def __init__(self, job_id: int, fn: Callable[[Callable, Callable], Any], signals: JobSignals):
        super().__init__()
        self.setAutoDelete(True)
        self.job_id = job_id
        self.fn = fn
        self.signals = signals
        self.stop = threading.Event()
        self._last = 0.0

    def cancel(self) -> None:
        self.stop.set()

    def emit_partial(self, payload) -> None:
        self._emit("partial", payload)

    def _progress(self, fraction: float, message: str) -> None:
        now = time.monotonic()
        # at most ten a second: the fill panel shows the newest four times a second
        if now - self._last >= PROGRESS_EVERY_S or fraction >= 1.0:
            self._last = now
            self._emit("progress", float(fraction), str(message))

    def _emit(self, signal: str, *args) -> None:
        """Emit unless the receiving window is gone (closed while this job ran): then the
        result has nobody to go to, and the thread just ends."""
        try:
            getattr(self.signals, signal).emit(self.job_id, *args)
        except RuntimeError:
            pass

    def run(self) -> None:
        try:
            result = self.fn(self._progress, self.stop.is_set)
        except Cancelled:
            self._emit("cancelled")
        except Exception as e:  # the technician sees the reason; the app keeps running
            if self.stop.is_set():  # cancelled, and failed on the way out (e.g. the app is closing)
                self._emit("cancelled")
                return
            detail = str(e) or type(e).__name__
            if not isinstance(e, (MocapfillError, ValueError, OSError)):  # a bug: keep its trace
                log.exception("background job %d failed", self.job_id)
                detail = f"{type(e).__name__}: {detail}\n\n{traceback.format_exc(limit=3)}"
            else:
                log.warning("background job %d: %s", self.job_id, detail)
            self._emit("failed", detail)
        else:
            self._emit("cancelled" if self.stop.is_set() else "finished", *(() if self.stop.is_set() else (result,)))


class FillRequest(QtCore.QObject):
    """One fill request as the GUI sees it; the result arrives through the controller."""

    def __init__(self, job_id: int, gaps: list[Gap], options: FillOptions, session: object = None):
        super().__init__()
        self.job_id = job_id
        self.gaps = gaps
        self.options = options
        self.session = session  # the review it was asked for: a result for a take closed meanwhile is dropped
        self.started = time.perf_counter()
        self.prepared = None  # what ``after`` returned in the worker (e.g. candidate ids)
        self.refining: set[Gap] = set(gaps)  # gaps whose result may still change
        self.shown: dict[Gap, object] = {}  # the outcome last put into the session per gap
        self.pushed: list = []  # undo commands this request pushed (taken back if it is cancelled)
        self.before: dict = {}  # the session's entries for ``gaps`` when it was asked for
        self.first_shown: float | None = None  # seconds from the request to its first candidate
        self.first_partial = True  # no partial result handed on yet
        self.cancel_asked: float | None = None  # perf_counter() when Cancel was pressed


class FillController(QtCore.QObject):
    """Starts fills; a newer request touching the same gaps cancels the older one."""

    progress = QtCore.Signal(float, str)
    partial = QtCore.Signal(object, object, object)  # FillRequest, outcomes, settled gaps (coalesced)
    finished = QtCore.Signal(object, object)  # FillRequest, list[FillOutcome]
    failed = QtCore.Signal(object, str)
    cancelled = QtCore.Signal(object)
    busy_changed = QtCore.Signal(bool)

    def __init__(self, parent=None, pool: QtCore.QThreadPool | None = None):
        super().__init__(parent)
        self.pool = pool or QtCore.QThreadPool.globalInstance()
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
        self._pending: dict[int, tuple[list, list, dict]] = {}
        self._flush = QtCore.QTimer(self)
        self._flush.setSingleShot(True)
        self._flush.setInterval(PARTIAL_GATHER_MS)
        self._flush.timeout.connect(self.flush_partial)

    @property
    def busy(self) -> bool:
        return bool(self.running)

    def submit(self, ctx: FillContext, gaps: list[Gap], options: FillOptions, after=None, session=None) -> FillRequest:
        """``after(outcomes)`` runs in the worker too (e.g. writing the values to the
        autosave); its result arrives as ``request.prepared``."""
        wanted = set(gaps)
        for job, req in list(self.running.values()):
            if wanted & set(req.gaps):
                job.cancel()
        job_id, self._next = self._next, self._next + 1
        req = FillRequest(job_id, list(gaps), options, session)
        prepared: dict = {}  # id(outcome) -> what ``after`` made of it, so nothing is written twice
        box: list[Job] = []

        def prepare(outcomes) -> dict:
            todo = [o for o in outcomes if id(o) not in prepared]
            if after is not None and todo:
                made = after(todo) or {}
                for o in todo:
                    prepared[id(o)] = (o, made.get(o.gap))
            return {o.gap: prepared[id(o)][1] for o in outcomes if id(o) in prepared and prepared[id(o)][1]}

        def partial(outcomes, settled) -> None:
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
        self.pool.start(job)
        return req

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

    def _on_partial(self, job_id: int, payload) -> None:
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

    def _on_finished(self, job_id: int, result) -> None:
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
        if req is not None:
            (self.cancelled if stale else self.failed).emit(*((req,) if stale else (req, message)))

    def _on_cancelled(self, job_id: int) -> None:
        self._pending.pop(job_id, None)
        req = self._take(job_id)
        if req is not None:
            self.cancelled.emit(req)


class BackgroundCall(QtCore.QObject):
    """Runs one plain function in the pool (loading a take, building a prior)."""

    finished = QtCore.Signal(object)
    failed = QtCore.Signal(str)
    cancelled = QtCore.Signal()
    progress = QtCore.Signal(float, str)

    def __init__(self, fn: Callable[[Callable, Callable], Any], parent=None):
        super().__init__(parent)
        self.signals = JobSignals(self)
        self.signals.finished.connect(lambda _i, r: self.finished.emit(r))
        self.signals.failed.connect(lambda _i, m: self.failed.emit(m))
        self.signals.cancelled.connect(lambda _i: self.cancelled.emit())
        self.signals.progress.connect(lambda _i, f, m: self.progress.emit(f, m))
        self.job = Job(0, fn, self.signals)

    def start(self) -> None:
        QtCore.QThreadPool.globalInstance().start(self.job)

    def cancel(self) -> None:
        """Ask the function to stop at its next ``cancel()`` check (closing the window)."""
        self.job.cancel()
