"""The prior fill on real takes: repeated motion recovered, seamless borders, one-sided gaps,
cancellation, and the neighbour trace the GUI draws."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions, GapFill, PriorTuning, Unfillable
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.prior.database import PriorError

ARM = ["LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN"]


@pytest.fixture(scope="module")
def hdm():
    from tests.conftest import TAKES, data_file

    return FillContext.from_take(load_take(data_file(TAKES, "HDM_mm_01-02_03_120.c3d")))


def _cut(ctx: FillContext, labels: list[str], start: int, stop: int):
    pos = ctx.positions.copy()
    idx = [ctx.labels.index(lab) for lab in labels]
    truth = pos[start:stop, idx].copy()
    pos[start:stop, idx] = np.nan
    return FillContext(pos, ctx.labels, ctx.rate, ctx.name), [Gap(i, start, stop) for i in idx], truth


def _values(res):
    assert all(isinstance(r, GapFill) for r in res), [getattr(r, "reason", "") for r in res]
    return np.stack([r.values for r in res], axis=1)


def test_repeated_motion_is_recovered_within_a_few_mm(hdm):
    # the take's first 600 frames played twice: the gap in the repeat has its exact match
    pos = np.concatenate([hdm.positions[:600], hdm.positions[:600]])
    ctx = FillContext(pos, hdm.labels, hdm.rate, "repeat")
    cut, gaps, truth = _cut(ctx, ARM, 900, 1020)
    res = fill_gaps(cut, gaps, FillOptions(method="prior", prior=None))
    err = np.linalg.norm(_values(res) - truth, axis=2)
    assert np.sqrt((err**2).mean()) < 5.0


def test_fill_joins_the_real_data_without_a_jump(hdm):
    cut, gaps, truth = _cut(hdm, ARM, 1500, 1740)
    res = fill_gaps(cut, gaps, FillOptions(method="prior", prior=None))
    vals = _values(res)
    for j, g in enumerate(gaps):
        m = g.marker
        steps = np.linalg.norm(np.diff(hdm.positions[1400:1900, m], axis=0), axis=1)
        typical = np.percentile(steps, 95)
        assert np.linalg.norm(vals[0, j] - cut.positions[g.start - 1, m]) < 1.5 * typical
        assert np.linalg.norm(vals[-1, j] - cut.positions[g.stop, m]) < 1.5 * typical
    # and far better than a straight line across the 2 s gap of a whole arm
    t = np.linspace(0, 1, 242)[1:-1, None, None]
    idx = [g.marker for g in gaps]
    line = (1 - t) * cut.positions[1499, idx] + t * cut.positions[1740, idx]
    rms = lambda v: np.sqrt((np.linalg.norm(v - truth, axis=2) ** 2).mean())  # noqa: E731
    assert rms(vals) < 0.6 * rms(line)


@pytest.mark.parametrize("where", ["start", "end"])
def test_gap_at_take_start_or_end(hdm, where):
    n = 120
    a, b = (0, n) if where == "start" else (hdm.n_frames - n, hdm.n_frames)
    cut, gaps, truth = _cut(hdm, ["LELB", "LWRA"], a, b)
    vals = _values(fill_gaps(cut, gaps, FillOptions(method="prior", prior=None)))
    assert np.isfinite(vals).all()
    border = b if where == "start" else a - 1
    edge = vals[-1] if where == "start" else vals[0]
    joined = np.linalg.norm(edge - cut.positions[border, [g.marker for g in gaps]], axis=1)
    assert joined.max() < 30.0
    assert np.sqrt((np.linalg.norm(vals - truth, axis=2) ** 2).mean()) < 150.0


def test_root_cluster_in_the_gap_still_fills(hdm):
    cut, gaps, truth = _cut(hdm, ["LFWT", "LBWT", "LTHI", "LKNE"], 2000, 2120)
    vals = _values(fill_gaps(cut, gaps, FillOptions(method="prior", prior=None)))
    assert np.sqrt((np.linalg.norm(vals - truth, axis=2) ** 2).mean()) < 120.0


def test_trace_shapes_weights_and_groups(hdm):
    cut, gaps, _ = _cut(hdm, ARM[:3], 800, 860)
    extra = Gap(hdm.labels.index("RKNE"), 3000, 3030)
    cut.positions[3000:3030, extra.marker] = np.nan
    res = fill_gaps(cut, gaps + [extra], FillOptions(method="prior", prior=None, k=8))
    for r in res:
        tr = r.neighbours
        n = r.gap.frames
        assert tr.start == r.gap.start
        assert tr.take_index.shape == tr.frame.shape == tr.weight.shape == (n, 8)
        assert tr.poses.shape == (n, 8, hdm.n_markers, 3) and tr.poses.dtype == np.float32
        assert np.allclose(tr.weight.sum(axis=1), 1.0, atol=1e-5)
        assert r.frame_cost.shape == (n,) and r.quality > 0 and r.quality_basis
        assert r.method == "prior" and r.params.k == 8 and r.params.database_frames > 0
        assert all(0 <= i < len(tr.sources) for i in np.unique(tr.take_index))
    # neighbour poses sit where the body is: the filled marker near its stick figures
    r0 = res[0]
    centre = np.nanmean(r0.neighbours.poses[:, :, r0.gap.marker], axis=1)
    assert np.median(np.linalg.norm(centre - r0.values, axis=1)) < 150.0
    assert res[0].group == res[1].group == res[2].group != res[3].group


def test_cancel_stops_the_fill(hdm):
    cut, gaps, _ = _cut(hdm, ARM, 100, 400)
    gaps = gaps + _cut(hdm, ARM, 2000, 2300)[1]
    cut.positions[2000:2300, [g.marker for g in gaps[:7]]] = np.nan
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(Cancelled):
        fill_gaps(cut, gaps, FillOptions(method="prior", prior=None), cancel=cancel)
    assert len(calls) <= 6


def test_mismatched_prior_and_missing_prior_are_clear(hdm, vendor_path):
    cut, gaps, _ = _cut(hdm, ARM[:1], 100, 130)
    with pytest.raises(PriorError, match=r"Vicon\.c3d: this prior take uses a 51-marker set .*; the take shares 1 of"):
        fill_gaps(cut, gaps, FillOptions(method="prior", prior=[str(vendor_path("Vicon.c3d"))]))
    with pytest.raises(PriorError, match="self_prior"):
        fill_gaps(cut, gaps, FillOptions(method="prior", prior=None, self_prior=False))


def test_marker_unknown_to_the_database_is_unfillable(hdm):
    pos = np.concatenate([hdm.positions, hdm.positions[:, :1] + 50.0], axis=1)
    labels = hdm.labels + ["EXTRA"]
    pos[200:260, -1] = np.nan
    pos[:, -1][::3] = np.nan  # seen in too few frames to be a database column
    pos[:, -1][1::3] = np.nan
    ctx = FillContext(pos, labels, hdm.rate, "x")
    res = fill_gaps(ctx, [Gap(len(labels) - 1, 200, 260)], FillOptions(method="prior", prior=None))
    assert isinstance(res[0], Unfillable) and "EXTRA" in res[0].reason


def test_scattered_short_gaps_share_one_search(hdm):
    rng = np.random.default_rng(3)
    pos = hdm.positions[:1500].copy()
    gaps, truth = [], []
    labelled = [i for i, lab in enumerate(hdm.labels) if not lab.startswith("*")]  # *0..*2 are not in a prior
    for m in rng.choice(labelled, 25, replace=False):
        a = int(rng.integers(20, 1400))
        n = int(rng.integers(5, 60))
        truth.append(pos[a : a + n, m].copy())
        pos[a : a + n, m] = np.nan
        gaps.append(Gap(int(m), a, a + n))
    ctx = FillContext(pos, hdm.labels, hdm.rate, "scattered")
    res = fill_gaps(ctx, gaps, FillOptions(method="prior", prior=None, prior_tuning=PriorTuning(index_budget_rows=0)))
    assert all(isinstance(r, GapFill) for r in res)
    kinds = {r.params.search for r in res}
    assert kinds == {"unit index", "shared all-marker index"} or kinds == {"shared all-marker index"}
    err = np.concatenate([np.linalg.norm(r.values - t, axis=1) for r, t in zip(res, truth)])
    assert np.sqrt((err**2).mean()) < 40.0
    for r in res:
        assert r.neighbours.poses.shape[:2] == r.neighbours.weight.shape == (r.gap.frames, 32)
