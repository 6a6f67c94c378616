"""The engine's shared caches under parallel fills: one build per key, no lost or torn entries."""

from __future__ import annotations

import threading
import time

import pytest

from mocapfill_gui.engine.api import Cancelled
from mocapfill_gui.engine.caching import BuildCache


def test_parallel_requests_for_one_key_build_it_once():
    cache: BuildCache[str, int] = BuildCache(max_items=4)
    builds = []
    start = threading.Barrier(8)

    def build():
        builds.append(1)
        time.sleep(0.05)
        return 42

    def ask(out):
        start.wait()
        out.append(cache.get("k", build))

    got: list[int] = []
    threads = [threading.Thread(target=ask, args=(got,)) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert got == [42] * 8 and len(builds) == 1 and cache.misses == 1 and cache.hits == 7


def test_different_keys_build_in_parallel_and_the_bound_holds():
    cache: BuildCache[int, int] = BuildCache(max_weight=10, weight=lambda v: v)
    inside = []
    both = threading.Barrier(2, timeout=5)

    def build(k):
        inside.append(k)
        both.wait()  # deadlocks (BrokenBarrierError) if builds of different keys were serialised
        return 6

    threads = [threading.Thread(target=cache.get, args=(k, lambda k=k: build(k))) for k in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(inside) == [1, 2] and len(cache) == 1  # 6 + 6 > 10: the older one went


def test_a_cancelled_build_stores_nothing_and_the_next_caller_builds():
    cache: BuildCache[str, str] = BuildCache()

    def cancelled():
        raise Cancelled()

    with pytest.raises(Cancelled):
        cache.get("k", cancelled)
    assert "k" not in cache and cache.get("k", lambda: "v") == "v"


def test_two_prior_fills_in_parallel_give_what_each_gives_alone(shared_take):
    """The GUI runs fills in worker threads at once; shared indexes must not mix them up."""
    import numpy as np

    from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import cut_at
    from mocapfill_gui.engine.prior.neighbours import CACHE

    ctx = FillContext.from_take(shared_take("85_02.c3d"))
    cuts = [cut_at(ctx, [ctx.labels.index(m) for m in ms], a, a + 120)
            for ms, a in ((("LWRA", "LWRB"), 200), (("RKNE", "RANK"), 500))]  # fmt: skip
    opts = FillOptions(method="prior")
    CACHE.clear()
    alone = [fill_gaps(c.ctx, c.gaps, opts) for c in cuts]
    CACHE.clear()
    together: list = [None, None]
    threads = [
        threading.Thread(target=lambda i=i: together.__setitem__(i, fill_gaps(cuts[i].ctx, cuts[i].gaps, opts)))
        for i in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(alone, together):
        assert all(isinstance(o, GapFill) for o in a + b)
        for x, y in zip(a, b):
            np.testing.assert_allclose(x.values, y.values)


class _ReleaseHook:
    """The cache's lock, calling ``hook()`` each time ``thread`` releases it while ``armed``: the
    test runs another caller at exactly that point between two of the cache's locked sections."""

    def __init__(self):
        self._lock = threading.Lock()
        self.armed = False
        self.thread: threading.Thread | None = None
        self.hook = lambda: None

    def __enter__(self):
        self._lock.acquire()
        return self

    def __exit__(self, *exc):
        self._lock.release()
        if self.armed and threading.current_thread() is self.thread:
            self.armed = False
            self.hook()
        return False


def test_a_caller_arriving_as_a_build_finishes_gets_that_build_not_a_second():
    """Between its build and storing the value the builder leaves the lock once; a caller
    that arrives right then must find the value (or wait for it), never build the key again."""
    cache: BuildCache[str, object] = BuildCache()
    probe = _ReleaseHook()
    cache._lock = probe  # type: ignore[assignment]
    builds: list[object] = []
    first_got: list[object] = []
    second: list[object] = []

    def build():
        value = object()
        builds.append(value)
        if threading.current_thread() is probe.thread:
            probe.armed = True  # from here on, the builder's next release runs the second caller
        return value

    def arrive():
        t = threading.Thread(target=lambda: second.append(cache.get("k", build)))
        t.start()
        t.join(10)
        assert not t.is_alive(), "the second caller waited on a build that had finished"

    probe.hook = arrive
    first = threading.Thread(target=lambda: first_got.append(cache.get("k", build)))
    probe.thread = first
    first.start()
    first.join(20)
    assert len(builds) == 1, "the key was built twice"
    assert first_got == second == builds and cache.misses == 1 and cache.hits == 1


def test_a_caller_waiting_for_anothers_build_hears_its_own_cancel():
    cache: BuildCache[str, int] = BuildCache()
    building, release = threading.Event(), threading.Event()
    waiting, cancelled = threading.Event(), threading.Event()

    def slow_build():
        building.set()
        release.wait(30)
        return 7

    def cancel() -> bool:
        waiting.set()  # polled while it waits: it is waiting now
        return cancelled.is_set()

    builder = threading.Thread(target=lambda: cache.get("k", slow_build))
    builder.start()
    assert building.wait(10)
    outcome: list[object] = []

    def wait_for_it():
        try:
            outcome.append(cache.get("k", lambda: 0, cancel=cancel))
        except Cancelled:
            outcome.append("cancelled")

    waiter = threading.Thread(target=wait_for_it)
    waiter.start()
    assert waiting.wait(10)
    cancelled.set()
    waiter.join(10)
    alive = waiter.is_alive()
    release.set()
    builder.join(10)
    assert not alive and outcome == ["cancelled"], "Cancel went unheard while waiting for another's build"
    assert cache.get("k", lambda: 0) == 7  # the build it waited for still landed, once


def test_a_waiter_whose_builder_failed_builds_the_key_itself_once():
    cache: BuildCache[str, int] = BuildCache()
    building, fail = threading.Event(), threading.Event()
    builds = []

    def failing():
        building.set()
        fail.wait(30)
        raise Cancelled()

    def good():
        builds.append(1)
        return 5

    def fails() -> None:
        with pytest.raises(Cancelled):
            cache.get("k", failing)

    first = threading.Thread(target=fails)
    first.start()
    assert building.wait(10)
    got: list[int] = []
    waiters = [threading.Thread(target=lambda: got.append(cache.get("k", good))) for _ in range(4)]
    for t in waiters:
        t.start()
    fail.set()
    for t in [first, *waiters]:
        t.join(20)
    assert got == [5] * 4 and builds == [1]
