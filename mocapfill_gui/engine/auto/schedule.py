"""The order of auto's work: one process, or two with the helper (``helper_process``).

Alone, auto runs its stages in turn (``choice`` module docstring). With the helper, the same
work is shared so that the result is the same to the bit: the classic jobs (``classic_jobs``)
go to whichever process is free, while this one fills the real gaps with the prior and tests
it in the same batches of the same groups as alone. A group is screened, and its prior tests
can start, once every classic job of its batch is in; batches are finished in order, so the
technician sees the same sequence of candidates, only sooner.

The prior's fill of the real gaps (one long call, which may also fail after a while) runs on a
thread of its own: meanwhile this thread keeps merging what the helper hands over, so classic
candidates show as soon as they exist and the bar moves, whatever the prior is doing.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections import deque
from collections.abc import Iterable, Iterator, Mapping
from concurrent import futures
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Protocol

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import Cancel, Cancelled, FillContext, FillOptions, FillOutcome
from mocapfill_gui.engine.auto import helper_process
from mocapfill_gui.engine.auto.classic_jobs import CheapJob, CheapResult, follow_ups
from mocapfill_gui.engine.grouping import Group

log = logging.getLogger(__name__)
FIRST_BATCH = 2  # groups in the first batch: their candidates show within a fraction of a second
BATCH_GROWTH = 4
POLL_S = 0.1  # how often a waiting run looks at Cancel and says what it waits for
# a batch this large is split: each method's real fills, then one job per test round, so the
# last (largest) batch's rigid work does not hold up one process while the other waits
SPLIT_GROUPS = 64


def sizes() -> Iterator[int]:
    """Batch sizes 2, 8, 32, …: early batches show results soon."""
    size = FIRST_BATCH
    while True:
        yield size
        size *= BATCH_GROWTH


def batches(n: int) -> Iterator[list[int]]:
    """Group (or to-do) indices ``0..n-1`` in batches of ``sizes()``, the last cut at ``n``."""
    at = 0
    for size in sizes():
        if at >= n:
            return
        yield list(range(at, min(n, at + size)))
        at += size


class Waiting(Protocol):
    def say_waiting(self, words: str) -> None: ...


class Stages(Protocol):
    """What the schedule orders: auto's run (``choice``), its stages called one by one.

    Candidates are indices into ``names``; ``cheap`` (classic) and ``costly`` (the prior) split them."""

    @property
    def ctx(self) -> FillContext: ...
    @property
    def options(self) -> FillOptions: ...
    @property
    def cancel(self) -> Cancel: ...
    @property
    def meter(self) -> Waiting: ...
    @property
    def names(self) -> tuple[str, ...]: ...
    @property
    def groups(self) -> list[Group]: ...
    @property
    def rounds(self) -> tuple[tuple[int, bool], ...]: ...
    @property
    def cheap(self) -> list[int]: ...
    @property
    def costly(self) -> list[int]: ...
    def helper_methods(self) -> tuple[str, ...] | None: ...
    def cheap_jobs(self, k: int, batch: list[int], part: str = "whole") -> list[CheapJob]: ...
    def cheap_stage(self, k: int, batch: list[int]) -> None: ...
    def run_cheap(self, job: CheapJob) -> CheapResult: ...
    def count_elsewhere(self, job: CheapJob, words: str) -> None: ...
    def merge_cheap(self, res: CheapResult) -> None: ...
    def cheap_done(self, batch: list[int]) -> None: ...
    def costly_real(self, c: int) -> None: ...
    def run_costly_real(self, c: int) -> dict[Gap, FillOutcome]: ...
    def apply_costly_real(self, c: int, out: Mapping[Gap, FillOutcome], groups: Iterable[int]) -> None: ...
    def screen(self, c: int, groups: Iterable[int] | None = None) -> list[int]: ...
    def shrink_costly(self, n_groups: int) -> None: ...
    def costly_tests(self, c: int, todo: list[int]) -> None: ...
    @property
    def rounds_fit(self) -> bool: ...
    def costly_test_batch(self, c: int, groups: list[int]) -> None: ...


def run_alone(a: Stages) -> None:
    for k, batch in enumerate(batches(len(a.groups))):
        a.cheap_stage(k, batch)
    for c in a.costly:
        _costly_alone(a, c)


def _costly_alone(a: Stages, c: int) -> None:
    a.costly_real(c)
    todo = a.screen(c)
    a.shrink_costly(len(todo))
    a.costly_tests(c, todo)


def run(a: Stages) -> None:
    """All of auto's tests and fills, with the helper where it pays."""
    n_gaps = sum(len(gr.gaps) for gr in a.groups)
    wanted = bool(a.cheap) and len(a.groups) > FIRST_BATCH and helper_process.wanted(n_gaps)  # else no jobs for it
    methods = a.helper_methods() if wanted else None
    if methods is None:
        run_alone(a)
        return
    _Shared(a, methods).run()


class _Shared:
    """The two-process schedule: classic jobs from one queue, the prior here."""

    def __init__(self, a: Stages, methods: tuple[str, ...]):
        self.a, self.methods = a, methods
        self.batches = list(batches(len(a.groups)))
        self.jobs: deque[CheapJob] = deque()
        self.lock = threading.Lock()
        self.more = threading.Condition(self.lock)  # a job was queued, or a "real" job ended
        self.real_running = 0  # "real" jobs taken whose test rounds are not queued yet
        self.stopping = False
        self.n_jobs = 0
        per_method = [1 + len(a.rounds) if k and self._split(b) else 1 for k, b in enumerate(self.batches)]
        self.left = [len(a.cheap) * n for n in per_method]  # jobs of each batch not yet merged
        self.handed = 0  # batches whose classic results were handed over, in order
        self.finished = 0  # of those, the batches screened for the costly method's tests
        self.costly = a.costly[0] if a.costly else None
        self.real: dict[Gap, FillOutcome] | None = None  # the costly method's real fills, applied per group as screened
        self.real_run: Future[dict[Gap, FillOutcome]] | None = None  # those fills, being made on their own thread
        self.todo: list[int] = []
        self.tested = 0  # to-do groups whose costly tests ran
        self.test_sizes = sizes()  # the costly tests' batches as alone; the last is cut when all are screened
        self.next_tests = next(self.test_sizes)

    def take(self, wait: bool = False) -> CheapJob | None:
        """The next classic job; with ``wait`` (the helper's feed thread), while a "real" job runs
        here its test rounds are still to come, so wait for them rather than stop."""
        with self.more:
            while not self.jobs and wait and self.real_running and not self.stopping:
                self.more.wait(POLL_S)
            if not self.jobs:
                return None
            job = self.jobs.popleft()
            self.real_running += job.part == "real"
            return job

    @staticmethod
    def _split(batch: list[int]) -> bool:
        return len(batch) >= SPLIT_GROUPS

    def follow(self, res: CheapResult) -> None:
        """A "real" job's test rounds go first in the queue (called by whichever thread got it)."""
        more = follow_ups(res)
        with self.more:
            self.jobs.extendleft(reversed(more))
            self.real_running -= res.job.part == "real"
            self.more.notify_all()

    def run(self) -> None:
        a = self.a
        helper = helper_process.Helper(a.ctx, a.options, self.methods, lambda: self.take(wait=True), self.follow)
        pool = ThreadPoolExecutor(1, thread_name_prefix="auto-prior")
        try:
            with self.lock:
                for k, b in enumerate(self.batches[1:], 1):
                    self.jobs.extend(a.cheap_jobs(k, b, "real" if self._split(b) else "whole"))
                self.n_jobs = sum(self.left[1:])
            for job in a.cheap_jobs(0, self.batches[0]):
                self._merge(a.run_cheap(job))
            while not self._step(helper, pool):
                pass
        finally:
            with self.more:
                self.stopping = True
                self.more.notify_all()
            helper.stop()  # at once (killed): its core goes to the prior's last steps
            pool.shutdown(wait=True)  # a cancelled prior stops at its next look at Cancel
        log.info("auto: the second process ran %d of %d classic jobs", helper.jobs_done, self.n_jobs)
        for c in a.costly[1:]:  # any further costly method, as alone
            _costly_alone(a, c)

    def _step(self, helper: helper_process.Helper, pool: ThreadPoolExecutor) -> bool:
        """One thing to do, most urgent first; True when everything is done."""
        a = self.a
        if a.cancel():
            raise Cancelled()
        self._collect(helper, wait=False)
        self._advance()
        if self._run_ready_tests():
            return False
        if self.costly is not None and self.real is None:
            if self.real_run is None:
                log.debug("auto: %s on the real gaps", a.names[self.costly])
                self.real_run = pool.submit(a.run_costly_real, self.costly)
            elif self.real_run.done():
                self.real = self.real_run.result()  # its Cancelled or error is raised here
            else:  # the helper's classic results are merged and handed over meanwhile (next step)
                futures.wait([self.real_run], timeout=POLL_S)
            return False
        job = self.take()
        if job is not None:
            log.debug("auto: %s %s of batch %d here", job.method, job.part, job.batch)
            res = a.run_cheap(job)
            self.follow(res)
            self._merge(res)
            return False
        if self.finished == len(self.batches) and self.tested == len(self.todo):
            return True
        self._collect(helper, wait=True)
        return False

    def _collect(self, helper: helper_process.Helper, wait: bool) -> None:
        """Merge what the helper finished; a job it gave back runs here next."""
        while True:
            try:
                job, res = helper.done.get(timeout=POLL_S) if wait else helper.done.get_nowait()
            except queue.Empty:
                if wait:
                    if not helper.busy and helper.done.empty():  # never hang on work nobody does
                        raise RuntimeError("auto: classic jobs were lost between the two processes") from None
                    doing = helper.current
                    what = f"{doing.method} on {doing.words}" if doing is not None else "its last job"
                    self.a.meter.say_waiting(f"the second process is testing {what}")
                return
            wait = False
            if res is None:
                with self.more:
                    self.jobs.appendleft(job)
                    self.real_running -= job.part == "real"
            else:
                log.debug("auto: %s %s of batch %d from the helper", job.method, job.part, job.batch)
                self.a.count_elsewhere(job, f"{job.method} tested near {job.words}")
                self._merge(res)

    def _merge(self, res: CheapResult) -> None:
        self.a.merge_cheap(res)
        self.left[res.job.batch] -= 1

    def _advance(self) -> None:
        """Hand over, in order, the batches whose classic jobs are all in; once the prior's real
        fills exist, screen those batches' groups for its tests."""
        a = self.a
        while self.handed < len(self.batches) and self.left[self.handed] == 0:
            log.debug("auto: batch %d handed over", self.handed)
            a.cheap_done(self.batches[self.handed])
            self.handed += 1
        if self.costly is None:
            self.finished = self.handed
            return
        if self.real is None:
            return  # screening needs the prior's own estimates
        while self.finished < self.handed:
            batch = self.batches[self.finished]
            a.apply_costly_real(self.costly, self.real, batch)
            self.todo.extend(a.screen(self.costly, batch))
            self.finished += 1
            if self.finished == len(self.batches):
                a.shrink_costly(len(self.todo) - self.tested)

    def _run_ready_tests(self) -> bool:
        """The next batch of the prior's tests, if its groups are all screened; where the test
        rounds do not fit in memory at once, all of them round by round once every group is
        screened (``choice._Auto.costly_tests``), in the same batches."""
        if self.costly is None or self.tested == len(self.todo):
            return False
        if not self.a.rounds_fit:
            if self.finished < len(self.batches):
                return False
            self.a.costly_tests(self.costly, self.todo)
            self.tested = len(self.todo)
            return True
        end = self.tested + self.next_tests
        if end > len(self.todo) and self.finished < len(self.batches):
            return False  # more groups may join this batch
        groups = self.todo[self.tested : min(end, len(self.todo))]
        log.debug("auto: testing %s on %d groups", self.a.names[self.costly], len(groups))
        self.a.costly_test_batch(self.costly, groups)
        self.tested += len(groups)
        if self.tested == end:
            self.next_tests = next(self.test_sizes)
        return True
