"""Memory of a fill grows linearly with the take (auto on a 120k-frame take once needed 7.2 GB).
Peak traced memory (numpy's allocations are traced) of auto at N and 2N frames of a real take,
gaps cut in proportion; benchmarks/long_take.py measures the real sizes."""

from __future__ import annotations

import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, FillContext, FillOptions
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only
from mocapfill_gui.engine.prior import estimate, neighbours, normalise

# what the command line passes (no neighbour poses kept for a view), with fewer candidates and
# rounds than the default so the test stays quick: the prior and its per-round shares are what grew
OPTIONS = FillOptions(method="auto", neighbour_poses=False, auto=AutoTuning(candidates=("prior", "spline"), rounds=2))


def _peak(ctx: FillContext, gaps) -> int:
    for cache in (neighbours.CACHE, normalise._ROOTS, estimate._RIGIDITY, estimate._RIGIDITY_PARTS,
                  estimate._RIGIDITY_COLUMNS):  # fmt: skip
        cache.clear()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        out = fill_gaps(ctx, gaps, OPTIONS)
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    assert sum(hasattr(o, "values") for o in out) >= 0.9 * len(gaps)
    return peak


def _tiled(ctx: FillContext, copies: int):
    long = replace(ctx, positions=np.tile(ctx.positions, (copies, 1, 1)))
    cut = cut_scattered(long, 0.004, 0.3, np.random.default_rng(5))
    return cut.ctx, cut.gaps


@pytest.mark.slow
def test_auto_memory_grows_linearly_with_the_take(take_path):
    ctx = labelled_only(FillContext.from_take(load_take(take_path("85_02.c3d"))))
    n_ctx, n_gaps = _tiled(ctx, 2)
    d_ctx, d_gaps = _tiled(ctx, 4)
    small, double = _peak(n_ctx, n_gaps), _peak(d_ctx, d_gaps)
    added = (double - small) / (d_ctx.n_frames - n_ctx.n_frames)
    print(
        f"peak traced: {small / 2**20:.1f} MB at {n_ctx.n_frames} frames, {double / 2**20:.1f} MB at "
        f"{d_ctx.n_frames}: {added / 1024:.1f} KB per added frame"
    )
    assert double < 2 * small  # linear with a constant part (quadratic would be 4x the growing part)
    assert added < 12 * 1024  # measured 7 KB; the 7.2 GB of a 120k-frame take was 60 KB per frame


def test_the_command_line_keeps_no_neighbour_poses():
    """They are for the 3-D view; on a 120k-frame take they were gigabytes."""
    from mocapfill_gui.cli.fill_cmd import options_from_args
    from mocapfill_gui.cli.main import build_parser

    args = build_parser().parse_args(["fill", "in.c3d", "-o", "out.c3d"])
    assert options_from_args(args).neighbour_poses is False


@pytest.mark.slow
def test_auto_with_its_round_shares_bounded_fills_the_same(take_path, monkeypatch):
    """Where the test rounds' shared priors do not fit at once, the prior is tested round by
    round, each round's share made once (not once per batch and round), and nothing changes."""
    from mocapfill_gui.engine.auto import choice
    from mocapfill_gui.engine.prior import reuse

    ctx = labelled_only(FillContext.from_take(load_take(take_path("85_02.c3d"))))
    cut = cut_scattered(ctx, 0.01, 0.3, np.random.default_rng(2))
    opts = replace(OPTIONS, auto=AutoTuning(candidates=("prior", "spline"), rounds=4))
    free = fill_gaps(cut.ctx, cut.gaps, opts)
    made: list[int] = []
    resolve = reuse.resolve_prior
    monkeypatch.setattr(reuse, "resolve_prior", lambda *a, **k: made.append(1) or resolve(*a, **k))
    monkeypatch.setattr(choice, "SHARED_BYTES", 1)  # one round's share at a time
    bounded = fill_gaps(cut.ctx, cut.gaps, opts)
    assert len(made) == 4  # one share per round
    assert [o.method for o in free] == [o.method for o in bounded]
    for a, b in zip(free, bounded):
        assert np.array_equal(a.values, b.values) and a.quality == b.quality
