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
