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
from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions
from mocapfill_gui.engine.dispatch import fill_gaps

log = logging.getLogger(__name__)


class JobSignals(QtCore.QObject):
    progress = QtCore.Signal(int, float, str)  # job id, fraction, message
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

    def _progress(self, fraction: float, message: str) -> None:
        now = time.monotonic()
        if now - self._last >= 0.05 or fraction >= 1.0:  # at most 20 signals a second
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


class FillController(QtCore.QObject):
    """Starts fills; a newer request touching the same gaps cancels the older one."""

    progress = QtCore.Signal(float, str)
    finished = QtCore.Signal(object, object)  # FillRequest, list[FillOutcome]
    failed = QtCore.Signal(object, str)
    cancelled = QtCore.Signal(object)
    busy_changed = QtCore.Signal(bool)

    def __init__(self, parent=None, pool: QtCore.QThreadPool | None = None):
        super().__init__(parent)
        self.pool = pool or QtCore.QThreadPool.globalInstance()
        self.signals = JobSignals(self)
        self.signals.progress.connect(self._on_progress)
        self.signals.finished.connect(self._on_finished)
        self.signals.failed.connect(self._on_failed)
        self.signals.cancelled.connect(self._on_cancelled)
        self._next = 1
        self.running: dict[int, tuple[Job, FillRequest]] = {}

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

        def work(progress, cancel):
            outcomes = fill_gaps(ctx, list(gaps), options, progress, cancel)
            if cancel():
                raise Cancelled()
            return outcomes, (after(outcomes) if after else None)

        job = Job(job_id, work, self.signals)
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

    def _on_finished(self, job_id: int, result) -> None:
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
        stale = not self._current(job_id)
        req = self._take(job_id)
        if req is not None:
            (self.cancelled if stale else self.failed).emit(*((req,) if stale else (req, message)))

    def _on_cancelled(self, job_id: int) -> None:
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
