"""Background work: one QRunnable per request, results back through queued signals.

The engine knows nothing of Qt: it gets a plain ``progress(fraction, message)`` and a
``cancel()`` callable. The worker only emits signals from a ``JobSignals`` holder that lives
in the GUI thread, so every slot runs there (queued connection); no widget is touched from
the worker and nobody polls the event loop.

Every job a window starts belongs to its ``WorkerGroup`` (after Orange3's ``ConcurrentMixin``,
which shuts its tasks down with the widget): closing the window cancels them and waits for
them, and the review's one-writer lock is given up only once no job that may still write the
review is left (``when_idle``). A call that a newer one of its kind replaces (``CallSlot``) is
cut off: its result never reaches the window.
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
from mocapfill_gui.engine import Cancelled

log = logging.getLogger(__name__)
PROGRESS_EVERY_S = 0.1


class JobSignals(QtCore.QObject):
    progress = QtCore.Signal(int, float, str)  # job id, fraction, message
    partial = QtCore.Signal(int, object)  # job id, results before the end (fills: outcomes, settled, ids)
    finished = QtCore.Signal(int, object)  # job id, result
    failed = QtCore.Signal(int, str)  # job id, message for the technician
    cancelled = QtCore.Signal(int)


Progress = Callable[[float, str], None]
Work = Callable[[Progress, Callable[[], bool]], Any]


class Job(QtCore.QRunnable):
    """Runs ``fn(progress, cancel)`` in the pool; exceptions become ``failed``."""

    def __init__(self, job_id: int, fn: Work, signals: JobSignals):
        super().__init__()
        self.setAutoDelete(True)
        self.job_id = job_id
        self.fn = fn
        self.signals = signals
        self.stop = threading.Event()
        self.ended: Callable[[Job], None] | None = None  # the group's bookkeeping, in the worker thread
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
            self._run()
        finally:
            if self.ended is not None:
                self.ended(self)

    def _run(self) -> None:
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


class WorkerGroup:
    """The jobs one window started, so closing it can cancel them, wait for exactly them, and
    give up a resource (the review's lock) only once no job that may write it still runs.

    Thread-safe: jobs end in worker threads, the window asks from the GUI thread."""

    def __init__(self, pool: QtCore.QThreadPool | None = None):
        self.pool = pool or QtCore.QThreadPool.globalInstance()
        self._cond = threading.Condition()
        self._running: dict[Job, object] = {}  # job -> what it may write (None: nothing of ours)
        self._waiting: list[tuple[object, Callable[[], None]]] = []  # (resource, run once it is free)

    def start(self, job: Job, writes: object = None) -> None:
        """Run ``job`` in the pool; ``writes``: a resource it may write while it runs."""
        with self._cond:
            self._running[job] = writes
        job.ended = self._ended
        self.pool.start(job)

    @property
    def running(self) -> int:
        with self._cond:
            return len(self._running)

    def cancel_all(self) -> None:
        with self._cond:
            jobs = list(self._running)
        for job in jobs:
            job.cancel()

    def wait(self, timeout_ms: int) -> bool:
        """Wait until every job of the group has ended; False if some still run at the time-out."""
        deadline = time.monotonic() + timeout_ms / 1000
        with self._cond:
            while self._running:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def when_idle(self, resource: object, fn: Callable[[], None]) -> None:
        """Run ``fn`` now if no job writes ``resource``, else in the thread of the last one to end."""
        with self._cond:
            busy = self._writes(resource)
            if busy:
                self._waiting.append((resource, fn))
        if not busy:
            fn()

    def _writes(self, resource: object) -> bool:
        return any(w is resource for w in self._running.values())

    def _ended(self, job: Job) -> None:
        with self._cond:
            self._running.pop(job, None)
            due = [fn for r, fn in self._waiting if not self._writes(r)]
            self._waiting = [(r, fn) for r, fn in self._waiting if self._writes(r)]
            self._cond.notify_all()
        for fn in due:
            try:
                fn()
            except Exception:  # a clean-up that fails must not take the worker thread down
                log.exception("clean-up after the last background job failed")


class BackgroundCall(QtCore.QObject):
    """Runs one plain function in the pool (loading a take, checking or building a prior)."""

    finished = QtCore.Signal(object)
    failed = QtCore.Signal(str)
    cancelled = QtCore.Signal()
    progress = QtCore.Signal(float, str)

    def __init__(self, fn: Work, group: WorkerGroup, parent: QtCore.QObject | None = None):
        super().__init__(parent)
        self.group = group
        self.superseded = False  # a newer call of its kind replaced it: nothing it says is heard
        self.signals = JobSignals(self)
        self.signals.finished.connect(lambda _i, r: self._relay(self.finished, r))
        self.signals.failed.connect(lambda _i, m: self._relay(self.failed, m))
        self.signals.cancelled.connect(lambda _i: self._relay(self.cancelled))
        self.signals.progress.connect(lambda _i, f, m: self._relay(self.progress, f, m))
        self.job = Job(0, fn, self.signals)

    def _relay(self, signal, *args) -> None:
        if not self.superseded:
            signal.emit(*args)

    def start(self) -> None:
        self.group.start(self.job)

    def cancel(self) -> None:
        """Ask the function to stop at its next ``cancel()`` check (closing the window)."""
        self.job.cancel()


class CallSlot:
    """The one current call of a kind (the take being read, the prior being checked): a newer
    call supersedes the one before, whose answer then reaches nobody (it may still run to its
    end: a take read cannot stop half-way, and what it read is dropped)."""

    def __init__(self) -> None:
        self.call: BackgroundCall | None = None

    def start(self, call: BackgroundCall, cancel_old: bool = False) -> BackgroundCall:
        old = self.call
        if old is not None:
            old.superseded = True
            if cancel_old:
                old.cancel()
        self.call = call
        call.start()
        return call

    def cancel(self) -> None:
        if self.call is not None:
            self.call.cancel()

    def holds(self, call: BackgroundCall) -> bool:
        return self.call is call
