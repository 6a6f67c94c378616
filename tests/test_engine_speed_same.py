"""Speed-ups that must not change a single fill: the local border and side-frame
searches, the windowed search for hold-out stretches and the vectorised rigidity spread give the
same numbers as the whole-take searches they replace, which are kept here as the reference."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from conftest import VENDORS
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine import clusters
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
from mocapfill_gui.engine.classic import donors, fills, quality
from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only


def borders_ref(view, gap):
    vis = view.visible[:, gap.marker]
    before = np.flatnonzero(vis[: gap.start])
    after = np.flatnonzero(vis[gap.stop :])
    return (int(before[-1]) if before.size else None, int(after[0]) + gap.stop if after.size else None)


def side_frames_ref(view, gap, markers, window):
    b, a = borders_ref(view, gap)
    need = np.asarray(view.visible[:, [gap.marker, *markers]].all(axis=1))
    none = np.zeros(0, dtype=int)
    lo = max(0, b - window + 1) if b is not None else 0
    before = np.flatnonzero(need[lo : b + 1]) + lo if b is not None else none
    after = np.flatnonzero(need[a : a + window]) + a if a is not None else none
    return before, after


def nearest_ref(ok, length, pad, centre, k):
    starts = quality._valid_starts(ok, length, pad)
    return quality._nearest_disjoint(starts, length, centre, k) if starts.size else None


def spread_ref(positions, idx):
    n = len(idx)
    spread = np.full((n, n), np.inf)
    for a, b in combinations(range(n), 2):
        d = np.linalg.norm(positions[:, idx[a]] - positions[:, idx[b]], axis=1)
        d = d[np.isfinite(d)]
        if d.size >= 10 and d.mean() > 0:
            spread[a, b] = spread[b, a] = d.std() / d.mean() + 1e-3 * (d.size < positions.shape[0] / 2)
    return spread


def _cut(take_path, name, fraction=0.02, seed=4):
    ctx = labelled_only(FillContext.from_take(load_take(take_path(name))))
    return cut_scattered(ctx, fraction, 0.4, np.random.default_rng(seed))


def _runs(ctx, gaps):
    opts = FillOptions()
    return {
        m: getattr(fills, f"run_{m}")(ctx, gaps, opts, lambda f, s: None, lambda: False)
        for m in ("linear", "spline", "pattern", "rigid")
    }


def _same(a, b):
    assert type(a) is type(b)
    if isinstance(a, GapFill):
        assert np.array_equal(a.values, b.values) and a.quality == b.quality and a.donors == b.donors
        assert a.params == b.params and a.auto == b.auto and a.quality_basis == b.quality_basis
    else:
        assert a.reason == b.reason


@pytest.mark.parametrize("name", ["01_01.c3d", "Vicon.c3d"])
def test_classic_fills_are_unchanged_by_the_local_searches(shared_take, take_path, name, monkeypatch):
    if name == "Vicon.c3d":  # its own real gaps
        from mocapfill_gui.core.gaps import find_gaps

        ctx = FillContext.from_take(shared_take(name, VENDORS))
        gaps = find_gaps(ctx.positions).gaps
    else:
        cut = _cut(take_path, name)
        ctx, gaps = cut.ctx, cut.gaps
    fast = _runs(ctx, gaps)
    for mod in (donors, fills):
        monkeypatch.setattr(mod, "borders", borders_ref)
        if hasattr(mod, "side_frames"):
            monkeypatch.setattr(mod, "side_frames", side_frames_ref)
    monkeypatch.setattr(quality, "_tests_near", nearest_ref)
    slow = _runs(ctx, gaps)
    for m in fast:
        for a, b in zip(fast[m], slow[m], strict=True):
            _same(a, b)


def test_tests_near_equals_the_whole_take_search():
    rng = np.random.default_rng(0)
    for _ in range(300):
        n = int(rng.integers(50, 30_000))
        ok = rng.random(n) > rng.choice([0.01, 0.1, 0.5, 0.9])
        if rng.random() < 0.3:  # long hidden stretches, as near a body part that vanished
            a = int(rng.integers(0, n))
            ok[a : a + int(rng.integers(1, n))] = False
        length, pad = int(rng.integers(1, 400)), int(rng.integers(1, 4))
        centre = float(rng.uniform(0, n))
        assert quality._tests_near(ok, length, pad, centre, 6) == nearest_ref(ok, length, pad, centre, 6)


def test_borders_equal_the_whole_take_search(take_path):
    cut = _cut(take_path, "85_12.c3d", 0.05)
    view = donors.TakeView.of(cut.ctx)
    for g in cut.gaps:
        assert donors.borders(view, g) == borders_ref(view, g)
        ref = side_frames_ref(view, g, [0, 5, 9], 120)
        got = donors.side_frames(view, g, [0, 5, 9], 120)
        assert all(np.array_equal(x, y) for x, y in zip(got, ref))


@pytest.mark.parametrize("name", ["01_01.c3d", "Vicon.c3d", "BTS.c3d"])
def test_rigidity_spread_is_bit_identical(take_path, vendor_path, name):
    t = load_take(take_path(name) if name == "01_01.c3d" else vendor_path(name))
    idx = list(range(t.n_markers))
    assert np.array_equal(clusters._pairwise_distance_spread(t.positions, idx), spread_ref(t.positions, idx))


def test_distance_sums_in_blocks_equal_one_reduction(shared_take, monkeypatch):
    from mocapfill_gui.engine.prior import estimate

    pos = shared_take("01_01.c3d").positions
    pose = np.tile(pos, (1, 3, 1))[np.linspace(0, len(pos) - 1, 400).astype(int)]  # 126 markers, gaps and all
    sq = np.einsum("fmc,fmc->fm", pose, pose)
    d = np.sqrt(np.maximum(sq[:, :, None] + sq[:, None] - 2 * np.einsum("fmc,fnc->fmn", pose, pose), 0.0))
    ok = np.isfinite(d)
    d = np.where(ok, d, 0.0)
    whole = (d.sum(axis=0), (d * d).sum(axis=0), ok.sum(axis=0))
    for block in (estimate.DISTANCE_BLOCK_BYTES, 8 * 126 * 126 * 7, 1):
        monkeypatch.setattr(estimate, "DISTANCE_BLOCK_BYTES", block)
        assert all(np.array_equal(a, b) for a, b in zip(estimate._distance_sums(pose), whole))


@pytest.mark.parametrize("frames, points", [(50, 4), (1200, 4), (30, 6)])
def test_unweighted_rigid_fit_equals_unit_weights(frames, points):
    """The unweighted fit skips its products with ones; with four or more points both paths meet
    the same rotation code, so the answers must agree to the bit."""
    from mocapfill_gui.engine.rigid_fit import rigid_fit

    rng = np.random.default_rng(frames)
    ref = rng.normal(size=(points, 3)) * 100
    obs = rng.normal(size=(frames, points, 3)) * 100 + 500
    plain, weighted = rigid_fit(ref, obs), rigid_fit(ref, obs, np.ones((frames, points)))
    assert np.array_equal(plain[0], weighted[0]) and np.array_equal(plain[1], weighted[1])


@pytest.mark.parametrize("name", ["01_01.c3d", "Vicon.c3d", "85_12.c3d"])
def test_spline_holdouts_as_one_spline_are_unchanged(shared_take, take_path, name, monkeypatch):
    """The spline's hold-out stretches fitted as one many-column spline give each stretch's own
    spline to the bit: every quality and basis as with one spline per stretch."""
    if name == "Vicon.c3d":
        from mocapfill_gui.core.gaps import find_gaps

        ctx = FillContext.from_take(shared_take(name, VENDORS))
        gaps = find_gaps(ctx.positions).gaps
    else:
        cut = _cut(take_path, name, 0.04)
        ctx, gaps = cut.ctx, cut.gaps
    calls = []
    real = fills._spline_tests
    monkeypatch.setattr(fills, "_spline_tests", lambda *a: calls.append(1) or real(*a))
    fast = fills.run_spline(ctx, gaps, FillOptions(), lambda f, s: None, lambda: False)
    assert len(calls) > 5

    def refuse(*a):
        raise ValueError("one spline per stretch")

    monkeypatch.setattr(fills, "_spline_tests", refuse)
    slow = fills.run_spline(ctx, gaps, FillOptions(), lambda f, s: None, lambda: False)
    assert sum(isinstance(o, GapFill) and o.quality is not None for o in fast) > 5
    for a, b in zip(fast, slow, strict=True):
        _same(a, b)


def _rotations_ref(h):
    """rigid_fit._rotations before its entries were split into contiguous arrays."""
    from mocapfill_gui.engine import rigid_fit as rf

    if len(h) < rf.POLAR_MIN_BATCH:
        return rf._svd_rotations(h)
    size = np.sqrt((h**2).sum(axis=(1, 2)))
    x = h / np.where(size > 0, size, 1.0)[:, None, None]
    good = rf._cofactor_det(x)[1] > rf.POLAR_MIN_DET
    xg = x[good]
    converged = np.zeros(len(xg), dtype=bool)
    for _ in range(rf.POLAR_ITERATIONS):
        cof, d = rf._cofactor_det(xg)
        inv_t = cof / d[:, None, None]
        g = np.sqrt(np.sqrt((inv_t**2).sum(axis=(1, 2)) / (xg**2).sum(axis=(1, 2))))[:, None, None]
        new = 0.5 * (g * xg + inv_t / g)
        converged = np.abs(new - xg).max(axis=(1, 2)) < 1e-13
        xg = new
        if converged.all():
            break
    rot = np.empty_like(h)
    rot[good] = np.transpose(xg, (0, 2, 1))
    redo = ~good
    redo[np.flatnonzero(good)[~converged]] = True
    if redo.any():
        rot[redo] = rf._svd_rotations(h[redo])
    return rot


def test_polar_rotations_on_entries_are_bit_identical(take_path, monkeypatch):
    """Random, reflected and degenerate matrices, then every rigid fill of a real take: the same
    rotations to the bit as the iteration on (n, 3, 3) arrays."""
    from mocapfill_gui.engine import rigid_fit as rf

    rng = np.random.default_rng(1)
    h = rng.normal(size=(3000, 3, 3)) * rng.choice([1e-3, 1, 1e3], (3000, 1, 1))
    h[::7] += 4 * np.eye(3)
    h[::11, 2] = 0.0  # rank 2
    h[::13, :, 0] *= -1  # reflections
    assert np.array_equal(rf._rotations(h), _rotations_ref(h))
    cut = _cut(take_path, "01_01.c3d", 0.03)
    fast = fills.run_rigid(cut.ctx, cut.gaps, FillOptions(), lambda f, s: None, lambda: False)
    monkeypatch.setattr(rf, "_rotations", _rotations_ref)
    slow = fills.run_rigid(cut.ctx, cut.gaps, FillOptions(), lambda f, s: None, lambda: False)
    assert sum(isinstance(o, GapFill) for o in fast) > 10
    for a, b in zip(fast, slow, strict=True):
        _same(a, b)
