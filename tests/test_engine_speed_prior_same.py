"""Speed-ups of the prior's compute paths (after the skeleton term came) checked against
the reference code they replace, kept here: on real takes, to the bit where the arithmetic is the
same, to ~1e-9 mm where a different (banded) solver does the same sums in another order."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from mocapfill_gui.engine.prior import distances, synthesis


def learn_ref(local, cols, partners=distances.PARTNERS):
    """distances.learn as first written: one nanpercentile per column."""
    n = len(local)
    if n == 0 or not cols:
        return distances.DistanceModel({})
    frames = local[np.unique(np.linspace(0, n - 1, min(n, distances.SAMPLE_FRAMES)).astype(int))]
    out = {}
    for c in cols:
        d = np.linalg.norm(frames - frames[:, c : c + 1], axis=2)
        seen = np.isfinite(d)
        count = seen.sum(axis=0)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lo, mid, hi = np.nanpercentile(d, [16, 50, 84], axis=0)
        sd = np.maximum(0.5 * (hi - lo), distances.MIN_SD_MM)
        ok = (
            (count >= distances.MIN_COMMON_FRAMES)
            & np.isfinite(mid)
            & (mid > 0)
            & (sd <= distances.MAX_RELATIVE_SD * mid)
        )
        ok[c] = False
        cand = np.flatnonzero(ok)
        best = cand[np.argsort(sd[cand], kind="stable")][:partners]
        out[c] = [(int(j), float(mid[j]), float(sd[j])) for j in best]
    return distances.DistanceModel(out)


def test_nan_percentiles_equal_numpy():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 20, 2000):
        d = rng.normal(size=(5, 9, n)) * 100
        d[rng.random(d.shape) < rng.choice([0.0, 0.3, 0.9])] = np.nan
        d[0, 0] = np.nan  # a slice with no finite value
        count = np.isfinite(d).sum(axis=-1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            want = np.nanpercentile(d, [16, 50, 84], axis=-1)
        got = distances._nan_percentiles(d, count)
        assert np.array_equal(got, want, equal_nan=True)


@pytest.mark.parametrize("name, block", [("01_01.c3d", None), ("HDM_mm_01-02_03_120.c3d", None), ("01_01.c3d", 1)])
def test_partners_learned_at_once_equal_one_column_at_a_time(shared_take, monkeypatch, name, block):
    pos = shared_take(name).positions.astype(float)
    pos[300:500, 3:9] = np.nan  # a hidden body part, as a prior run sees the take
    cols = list(range(pos.shape[1]))
    if block is not None:
        monkeypatch.setattr(distances, "LEARN_BLOCK_BYTES", block)
    assert distances.learn(pos, cols).partners == learn_ref(pos, cols).partners
    assert distances.learn(pos, cols[5:9]).partners == learn_ref(pos, cols[5:9]).partners


def _difference_rows(n_ext, order):
    if order == 1:
        return sp.diags([-np.ones(n_ext - 1), np.ones(n_ext - 1)], [0, 1], shape=(n_ext - 1, n_ext), format="csr")
    return sp.diags(
        [np.ones(n_ext - 2), -2 * np.ones(n_ext - 2), np.ones(n_ext - 2)],
        [0, 1, 2],
        shape=(n_ext - 2, n_ext),
        format="csr",
    )


def quadratic_ref(run, w_motion, w_smooth):
    """synthesis.quadratic as first written: the normal equations from sparse matrix products."""
    t_len = run.frames
    nb, na = len(run.before), len(run.after)
    n_ext = nb + t_len + na
    unknown = np.arange(nb, nb + t_len)
    known = np.r_[np.arange(nb), np.arange(nb + t_len, n_ext)]
    known_vals = np.concatenate([run.before, run.after]) if nb + na else np.zeros((0, 3))
    wp = np.broadcast_to(np.asarray(run.w_pose, float), (t_len,))
    blocks = [sp.diags(np.sqrt(wp)) @ sp.eye(t_len, n_ext, nb, format="csr")]
    rhs = [np.sqrt(wp)[:, None] * run.target]
    if w_motion > 0 and n_ext >= 2:
        d1 = _difference_rows(n_ext, 1)
        want = np.full((n_ext - 1, 3), np.nan)
        i = np.arange(t_len + 1)
        j = nb - 1 + i
        ok = (j >= 0) & (j <= n_ext - 2)
        want[j[ok]] = run.step[i[ok]]
        use = np.isfinite(want).all(axis=1) & (np.asarray(abs(d1[:, unknown]).sum(axis=1)).ravel() > 0)
        blocks.append(np.sqrt(w_motion) * d1[use])
        rhs.append(np.sqrt(w_motion) * want[use])
    if w_smooth > 0 and n_ext >= 3:
        d2 = _difference_rows(n_ext, 2)
        touches = np.asarray(abs(d2[:, unknown]).sum(axis=1)).ravel() > 0
        blocks.append(np.sqrt(w_smooth) * d2[touches])
        rhs.append(np.zeros((int(touches.sum()), 3)))
    a = sp.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    if len(known):
        b = b - a[:, known] @ known_vals
    au = a[:, unknown]
    return (au.T @ au).tocsc(), np.asarray(au.T @ b)


def gauss_newton_ref(x, h, g, pairs):
    """synthesis._gauss_newton as first written: J'J from a sparse Jacobian every step."""
    n = len(x)
    h3 = sp.kron(h, sp.eye(3), format="csc")
    g3 = g.ravel()
    energy = synthesis._quadratic_energy(x, h, g) + synthesis._skeleton_energy(x, pairs)
    p = len(pairs)
    rows = np.arange(p)
    sw = np.sqrt(pairs.weight)
    for _ in range(synthesis.GN_STEPS):
        other = np.where(pairs.b[:, None] >= 0, x[np.maximum(pairs.b, 0)], pairs.fixed)
        diff = x[pairs.a] - other
        dist = np.linalg.norm(diff, axis=1)
        out = synthesis._outside(dist, pairs)
        ok = (dist > synthesis.MIN_DISTANCE) & (out != 0)
        u = np.where(ok[:, None], diff / np.maximum(dist, synthesis.MIN_DISTANCE)[:, None], 0.0)
        r0 = np.where(ok, out, 0.0) * sw
        ju = u * sw[:, None]
        jr, jc, jv = [np.repeat(rows, 3)], [(3 * pairs.a[:, None] + np.arange(3)).ravel()], [ju.ravel()]
        moving = pairs.b >= 0
        if moving.any():
            jr.append(np.repeat(rows[moving], 3))
            jc.append((3 * pairs.b[moving][:, None] + np.arange(3)).ravel())
            jv.append(-ju[moving].ravel())
        jac = sp.csr_matrix((np.concatenate(jv), (np.concatenate(jr), np.concatenate(jc))), shape=(p, 3 * n))
        x0 = x.ravel()
        lhs = (h3 + jac.T @ jac).tocsc()
        rhs = g3 + jac.T @ (jac @ x0 - r0)
        step = np.asarray(spsolve(lhs, rhs)) - x0
        for _ in range(5):
            trial = (x0 + step).reshape(n, 3)
            e = synthesis._quadratic_energy(trial, h, g) + synthesis._skeleton_energy(trial, pairs)
            if e < energy:
                break
            step *= 0.5
        else:
            return x
        converged = energy - e < 1e-6 * max(energy, 1.0)
        x, energy = trial, e
        if converged:
            break
    return x


def solve_unit_ref(runs, w_motion, w_smooth, pairs=None, cancel=None):
    systems = [quadratic_ref(r, w_motion, w_smooth) for r in runs]
    h = sp.block_diag([s[0] for s in systems], format="csc")
    g = np.concatenate([s[1] for s in systems])
    x = np.asarray(spsolve(h, g)).reshape(-1, 3)
    if pairs is not None and len(pairs):
        x = gauss_newton_ref(x, h, g, pairs)
    return np.split(x, np.cumsum([r.frames for r in runs])[:-1])


def test_banded_normal_equations_equal_the_sparse_products():
    rng = np.random.default_rng(5)
    systems = []
    for t, nb, na in [(1, 2, 2), (2, 1, 1), (5, 0, 2), (7, 2, 0), (40, 1, 2), (120, 2, 2), (3, 0, 0)]:
        run = synthesis.Run(
            rng.normal(size=(t, 3)) * 50,
            np.where(rng.random((t + 1, 1)) < 0.1, np.nan, rng.normal(size=(t + 1, 3))),
            rng.normal(size=(nb, 3)) * 50,
            rng.normal(size=(na, 3)) * 50,
            rng.random(t),
        )
        for wm, ws in [(1.0, 1.0), (0.0, 3.0), (2.0, 0.0)]:
            h_ref, g_ref = quadratic_ref(run, wm, ws)
            bands, g = synthesis.quadratic(run, wm, ws)
            assert np.allclose(synthesis.banded_matrix([bands]).toarray(), h_ref.toarray(), rtol=1e-13, atol=1e-12)
            assert np.allclose(g, g_ref, rtol=1e-13, atol=1e-10)
            systems.append((bands, h_ref))
    # several runs of a unit, short ones among them, as one block-diagonal matrix
    whole = sp.block_diag([h for _, h in systems], format="csc").toarray()
    assert np.allclose(synthesis.banded_matrix([b for b, _ in systems]).toarray(), whole, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("part, w_skeleton", [("LWRA", 0.0), ("LWRA", 10.0), ("both arms", 10.0)])
@pytest.mark.slow
def test_prior_fills_with_the_banded_solve_equal_the_sparse_one(shared_take, take_path, monkeypatch, part, w_skeleton):
    """Real prior fills (01_01 with scattered gaps besides, the other actors as prior) with the
    banded solve and the directly assembled Gauss-Newton, and with the sparse ones first written. The
    quadratic optimum agrees to 1e-9 of the coordinates (Cholesky and sparse LU round
    differently); the skeleton term's Gauss-Newton stops on a relative energy change of 1e-6,
    so a rounding can end a gap's refinement one step earlier or later: measured up to
    3.2e-5 mm, allowed 1e-3 mm."""
    from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at, cut_scattered, labelled_only
    from mocapfill_gui.engine.prior import fill

    ctx = labelled_only(FillContext.from_take(shared_take("01_01.c3d")))
    markers = BODY_PARTS[part] if part in BODY_PARTS else [part]
    cut = cut_at(ctx, [ctx.labels.index(m) for m in markers], 1200, 1440)
    scattered = cut_scattered(cut.ctx, 0.02, 0.3, np.random.default_rng(2))
    prior = [str(take_path(n)) for n in ("85_02.c3d", "85_12.c3d")]
    # the hold-out's estimate is a second solve's error: it would carry the rounding into the quality
    tuning = replace(FillOptions().prior_tuning, holdout=False)
    opts = FillOptions(method="prior", prior=prior, neighbour_poses=False, w_skeleton=w_skeleton, prior_tuning=tuning)
    gaps = cut.gaps + [g for g in scattered.gaps if g.marker not in {x.marker for x in cut.gaps}]
    run = lambda: fill.run_prior(scattered.ctx, gaps, opts, lambda f, s: None, lambda: False)  # noqa: E731
    fast = run()
    monkeypatch.setattr(fill, "solve_unit", solve_unit_ref)
    slow = run()
    assert sum(isinstance(o, GapFill) for o in fast) > 10
    for a, b in zip(fast, slow, strict=True):
        assert type(a) is type(b)
        if isinstance(a, GapFill):
            err = np.abs(a.values - b.values).max()
            assert err <= (1e-9 * np.abs(b.values).max() if w_skeleton == 0 else 1e-3)
            assert a.quality == b.quality and a.params == b.params and a.auto == b.auto


@pytest.mark.slow
def test_auto_poses_only_the_fills_it_keeps_and_the_same_poses(shared_take, take_path, monkeypatch):
    """Auto's real prior fill leaves the neighbour poses for later and poses the fills it keeps:
    those get the very poses an eager fill makes (to the bit, one block per solve as before),
    and the fills auto drops are never posed."""
    from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import cut_at, cut_scattered, labelled_only
    from mocapfill_gui.engine.prior import trace

    ctx = labelled_only(FillContext.from_take(shared_take("01_01.c3d")))
    cut = cut_at(ctx, [ctx.labels.index(m) for m in ("LWRA", "LWRB", "LFIN")], 1200, 1320)
    sc = cut_scattered(cut.ctx, 0.004, 0.3, np.random.default_rng(4))
    gaps = cut.gaps + [g for g in sc.gaps if g.marker not in {x.marker for x in cut.gaps}]
    opts = FillOptions(method="auto", prior=[str(take_path("85_12.c3d"))], auto=replace(FillOptions().auto, rounds=2))
    made = []
    real_pose = trace.pose_neighbours
    monkeypatch.setattr(trace, "pose_neighbours", lambda *a: made.append(1) or real_pose(*a))
    lazy = fill_gaps(sc.ctx, gaps, opts)
    posed_lazily = len(made)
    real_trace = trace.neighbour_trace
    monkeypatch.setattr(trace, "neighbour_trace", lambda *a: real_trace(*a[:7], False))
    made.clear()
    eager = fill_gaps(sc.ctx, gaps, opts)
    kept = [o for o in lazy if isinstance(o, GapFill) and o.neighbours is not None]
    assert kept and posed_lazily < len(made)  # the dropped prior fills were never posed
    for a, b in zip(lazy, eager, strict=True):
        assert type(a) is type(b) and getattr(a, "method", None) == getattr(b, "method", None)
        if isinstance(a, GapFill) and a.neighbours is not None:
            assert a.neighbours.posing is None and a.neighbours.block is not None
            assert np.array_equal(a.neighbours.poses, b.neighbours.poses, equal_nan=True)
            assert np.array_equal(a.values, b.values)
