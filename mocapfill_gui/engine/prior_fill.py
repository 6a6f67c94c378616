"""The data-driven prior fill: neighbours from the database, then an exact quadratic solve.

Gaps are grouped into solve units (frames with requested missing markers, connected in
time). Per unit: normalise the take by its root, find the k nearest database poses on the
markers visible throughout the unit, take their kernel-regression mean as the pose target
and their velocities as the motion target, correct the actor offset (another body's marker
placement) from the frames around each gap, and solve E_pose + E_motion + E_smooth per
marker run with the real samples at both borders fixed. Optionally search again with the
filled pose (all markers as features) and solve once more.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import neighbours as nb
from mocapfill_gui.engine.fill_types import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    GapFill,
    NeighbourTrace,
    Progress,
    Unfillable,
)
from mocapfill_gui.engine.normalise import RootError, RootFrames, denormalise, kabsch_pairs, normalise, take_root
from mocapfill_gui.engine.prior_db import UNIT_SCALE, PriorDatabase, PriorError
from mocapfill_gui.engine.prior_resolve import resolve_prior, take_units
from mocapfill_gui.engine.synthesis import BORDER, solve_run

METHOD = "prior"
OFFSET_FRAMES = 12  # frames each side of a gap used to measure the actor offset
MAX_QUERIES = 90  # neighbour queries per unit; frames in between are interpolated
TAU = 0.1  # s; weight of velocity features (tau * velocity) against positions
CENTRE = False  # subtract each source's mean feature (actor placement) before matching
QUALITY_SCALE = 1.0  # neighbour spread -> expected RMS error (calibrated in benchmarks)

__all__ = ["run_prior", "resolve_prior", "PriorError"]


@dataclass
class Unit:
    start: int
    stop: int
    gaps: list[Gap]


@dataclass
class Prepared:
    """The take in database columns and root-local millimetres."""

    db: PriorDatabase
    scale: float  # take units -> mm
    take_col: np.ndarray  # (Mdb,) take marker index per database column, -1 if absent
    root: RootFrames
    local: np.ndarray  # (frames, Mdb, 3) with every requested gap hidden
    vel: np.ndarray  # (frames, Mdb, 3) root-local velocity, mm/s


def solve_units(gaps: list[Gap]) -> list[Unit]:
    units: list[Unit] = []
    for g in sorted(gaps, key=lambda g: (g.start, g.stop, g.marker)):
        if units and g.start <= units[-1].stop:
            units[-1].stop = max(units[-1].stop, g.stop)
            units[-1].gaps.append(g)
        else:
            units.append(Unit(g.start, g.stop, [g]))
    return units


def _prepare(ctx: FillContext, db: PriorDatabase, gaps: list[Gap], options: FillOptions) -> Prepared:
    scale = UNIT_SCALE.get(take_units(ctx, options, db.cluster), 1.0) / UNIT_SCALE.get(db.units, 1.0)
    take_col = np.array([ctx.labels.index(lab) if lab in ctx.labels else -1 for lab in db.labels])
    world = np.full((ctx.n_frames, len(db.labels), 3), np.nan)
    have = take_col >= 0
    world[:, have] = ctx.positions[:, take_col[have]] * scale
    col_of = {int(t): j for j, t in enumerate(take_col) if t >= 0}
    for g in gaps:
        if g.marker in col_of:
            world[g.start:g.stop, col_of[g.marker]] = np.nan
    _, root = take_root(world, db.labels, db.cluster)
    local = normalise(world, root)
    vel = np.gradient(local, 1.0 / ctx.rate, axis=0) if ctx.n_frames >= 3 else np.full_like(local, np.nan)
    return Prepared(db, scale, take_col, root, local, vel)


def _interp_rows(known_frames: np.ndarray, values: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Linear interpolation of (nq, ...) values at known frames to ``frames``."""
    flat = values.reshape(len(values), -1)
    out = np.empty((len(frames), flat.shape[1]), flat.dtype)
    for j in range(flat.shape[1]):
        out[:, j] = np.interp(frames, known_frames, flat[:, j])
    return out.reshape((len(frames),) + values.shape[1:])


@dataclass
class Estimate:
    frames: np.ndarray  # (n,) take frames covered, consecutive
    pose: np.ndarray  # (n, S, 3) kernel mean of target markers, root-local mm
    vel: np.ndarray  # (n, S, 3) mm/s
    spread: np.ndarray  # (n, S) weighted RMS distance of neighbours from their mean
    qframes: np.ndarray  # (nq,) frames actually queried
    rows: np.ndarray  # (nq, k) global database rows
    weight: np.ndarray  # (nq, k)


def anchor_markers(db: PriorDatabase, index: nb.NeighbourIndex, feats: list[int], targets: list[int], n: int) -> list[int]:
    """The ``n`` feature markers most rigidly tied to the targets across the database.

    Ranked by how little their distance to the nearest-tied target varies, so a leg gets
    the pelvis, not the other knee, and the arms get the upper trunk.
    """
    sample = index.rows[np.linspace(0, index.size - 1, min(index.size, 2000)).astype(np.int64)]
    pose = db.gather(sample, list(range(len(db.labels)))).astype(np.float64)
    d = np.linalg.norm(pose[:, feats][:, :, None] - pose[:, targets][:, None], axis=3)  # (n, F, S)
    spread = np.nanstd(d, axis=0).min(axis=1)
    return [feats[i] for i in np.argsort(spread)[:n]]


def _estimate(p: Prepared, index: nb.NeighbourIndex, query_pose: np.ndarray, query_vel: np.ndarray, qframes: np.ndarray, frames: np.ndarray,
              targets: list[int], anchors: list[int], options: FillOptions, cancel: Cancel) -> Estimate:
    """Kernel-regression targets; each neighbour is first moved onto the query's anchor markers.

    query_pose (nq, Mdb, 3) root-local pose of the queried frames (features must be finite).
    Aligning on the visible markers next to the gap removes what the root cannot: another
    spine bend or a slightly different pelvis placement in the neighbour.
    """
    feats = list(index.feature_cols)
    qfeat = nb.take_features(query_pose[:, feats], query_vel[:, feats], index.tau)
    if index.centres is not None:
        qfeat = qfeat - _take_centre(p, feats, index.tau)
    dist, rows = nb.query(p.db, index, qfeat, options.k, cancel)
    w = nb.kernel_weights(dist, float(options.extra.get("bandwidth", 1.0)))
    tp = p.db.gather(rows, targets, "pose").astype(np.float64)  # (nq, k, S, 3)
    tv = p.db.gather(rows, targets, "vel").astype(np.float64)
    mode = options.extra.get("align", "rigid")
    if mode != "none" and anchors:
        nq, k = rows.shape
        ap = p.db.gather(rows, anchors, "pose").astype(np.float64).reshape(nq * k, len(anchors), 3)
        aq = np.repeat(query_pose[:, anchors], k, axis=0)
        if mode == "rigid" and len(anchors) >= 3:
            rot, tr = kabsch_pairs(ap, aq)
        else:
            rot = np.broadcast_to(np.eye(3), (nq * k, 3, 3))
            tr = (aq - ap).mean(axis=1)
        tp = (np.einsum("bij,bsj->bsi", rot, tp.reshape(nq * k, -1, 3)) + tr[:, None]).reshape(tp.shape)
        tv = np.einsum("bij,bsj->bsi", rot, tv.reshape(nq * k, -1, 3)).reshape(tv.shape)
    mean = np.einsum("qk,qksc->qsc", w, tp)
    vel = np.einsum("qk,qksc->qsc", w, tv)
    spread = np.sqrt(np.einsum("qk,qks->qs", w, ((tp - mean[:, None]) ** 2).sum(axis=3)))
    return Estimate(frames, _interp_rows(qframes, mean, frames), _interp_rows(qframes, vel, frames),
                    _interp_rows(qframes, spread, frames), qframes, rows, w)


def _take_centre(p: Prepared, feats: list[int], tau: float) -> np.ndarray:
    """The take's mean feature vector, matching the per-source centres of the index."""
    f = nb.take_features(p.local[:, feats], p.vel[:, feats], tau)
    ok = np.isfinite(f).all(axis=1)
    return f[ok].mean(axis=0) if ok.any() else np.zeros(f.shape[1], np.float32)


def _centre(options: FillOptions) -> bool:
    return bool(options.extra.get("centre", CENTRE))


def _tau(options: FillOptions) -> float:
    return float(options.extra.get("tau", TAU))


def _query_frames(lo: int, hi: int, usable: np.ndarray) -> np.ndarray:
    cand = np.flatnonzero(usable) + lo
    if cand.size <= MAX_QUERIES:
        return cand
    pick = np.unique(np.linspace(0, cand.size - 1, MAX_QUERIES).round().astype(int))
    return cand[pick]


def _offset(p: Prepared, est: Estimate, col: int, s: int, g: Gap, frames_lo: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    def side(a: int, b: int):
        a, b = max(a, frames_lo), min(b, frames_lo + len(est.frames))
        if b <= a:
            return None
        actual = p.local[a:b, col]
        diff = actual - est.pose[a - frames_lo:b - frames_lo, s]
        ok = np.isfinite(diff).all(axis=1)
        return diff[ok].mean(axis=0) if ok.any() else None

    return side(g.start - OFFSET_FRAMES, g.start), side(g.stop, g.stop + OFFSET_FRAMES)


def _finite_run(samples: np.ndarray) -> np.ndarray:
    """The leading samples up to the first missing one."""
    ok = np.isfinite(samples).all(axis=1)
    n = int(np.argmin(ok)) if not ok.all() else len(ok)
    return samples[:n]


def _solve_gap(p: Prepared, est: Estimate, col: int, s: int, g: Gap, rate: float, options: FillOptions):
    lo = int(est.frames[0])
    before_off, after_off = _offset(p, est, col, s, g, lo)
    n = g.frames
    t = (np.arange(n + 2) / (n + 1.0))[:, None]  # 0 at the sample before, 1 at the sample after
    if before_off is None and after_off is None:
        offs = np.zeros((n + 2, 3))
    elif before_off is None or after_off is None:
        offs = np.repeat((before_off if after_off is None else after_off)[None], n + 2, axis=0)
    else:
        offs = (1 - t) * before_off + t * after_off
    sel = slice(g.start - lo, g.stop - lo)
    target = est.pose[sel, s] + offs[1:-1]
    # wanted step into frame i from frame i-1, from the neighbours' velocities (mm/s)
    ext = np.arange(g.start - 1, g.stop + 1) - lo
    inside = (ext >= 0) & (ext < len(est.frames))
    vel = np.full((n + 2, 3), np.nan)
    vel[inside] = est.vel[ext[inside], s]
    step = 0.5 * (vel[1:] + vel[:-1]) / rate + np.diff(offs, axis=0)
    before = _finite_run(p.local[max(g.start - BORDER, 0):g.start, col][::-1])[::-1]
    after = _finite_run(p.local[g.stop:g.stop + BORDER, col])
    x = solve_run(target, step, before, after, options.w_pose, options.w_motion, options.w_smooth)
    return x, offs[1:-1]


def _fill_unit(p: Prepared, unit: Unit, ctx: FillContext, options: FillOptions, cancel: Cancel, group: str) -> list[FillOutcome]:
    db = p.db
    col_of = {int(t): j for j, t in enumerate(p.take_col) if t >= 0}
    out: list[FillOutcome] = []
    todo = []
    for g in unit.gaps:
        if g.marker not in col_of:
            label = ctx.labels[g.marker] if g.marker < len(ctx.labels) else str(g.marker)
            out.append(Unfillable(g, METHOD, f"marker {label} is not in the prior database {db.name}"))
        else:
            todo.append(g)
    if not todo:
        return out
    targets = sorted({col_of[g.marker] for g in todo})
    lo, hi = max(0, unit.start - OFFSET_FRAMES), min(ctx.n_frames, unit.stop + OFFSET_FRAMES)
    vis = np.isfinite(p.local[lo:hi]).all(axis=2)  # (n, Mdb)
    in_unit = vis[unit.start - lo:unit.stop - lo]
    feats = [j for j in range(len(db.labels)) if j not in targets and in_unit[:, j].all()]
    if len(feats) < 3:
        return out + [Unfillable(g, METHOD, "fewer than three markers stay visible during this gap; "
                                            "nothing to match database poses on") for g in todo]
    try:
        index = nb.CACHE.get(db, tuple(feats), tuple(sorted(set(feats) | set(targets))), cancel=cancel, tau=_tau(options), centre=_centre(options))
    except nb.NoNeighbours as e:
        return out + [Unfillable(g, METHOD, f"{e} (database {db.name})") for g in todo]
    frames = np.arange(lo, hi)
    usable = vis[:, feats].all(axis=1) & np.isfinite(p.vel[lo:hi][:, feats]).all(axis=(1, 2))
    qf = _query_frames(lo, hi, usable)
    anchors = anchor_markers(db, index, feats, targets, int(options.extra.get("anchors", 6)))
    est = _estimate(p, index, p.local[qf], p.vel[qf], qf, frames, targets, anchors, options, cancel)
    solved = {}
    for g in todo:
        s = targets.index(col_of[g.marker])
        solved[g] = _solve_gap(p, est, col_of[g.marker], s, g, ctx.rate, options)
    for _ in range(int(options.extra.get("research", 0))):
        if cancel():
            raise Cancelled()
        est, solved = _research(p, unit, todo, targets, feats, anchors, solved, est, lo, hi, ctx, options, cancel, col_of)
    return out + _outcomes(p, unit, todo, targets, solved, est, ctx, options, group, col_of)


def _research(p, unit, todo, targets, feats, anchors, solved, est, lo, hi, ctx, options, cancel, col_of):
    """Search again with every marker as a feature, from the filled pose, and solve again."""
    filled = p.local[lo:hi].copy()
    for g, (x, _) in solved.items():
        filled[g.start - lo:g.stop - lo, col_of[g.marker]] = x
    allc = sorted(set(feats) | set(targets))
    fvel = np.gradient(filled, 1.0 / ctx.rate, axis=0)
    usable = np.isfinite(filled[:, allc]).all(axis=(1, 2)) & np.isfinite(fvel[:, allc]).all(axis=(1, 2))
    index = nb.CACHE.get(p.db, tuple(allc), tuple(allc), cancel=cancel, tau=_tau(options), centre=_centre(options))
    qf = _query_frames(lo, hi, usable)
    est = _estimate(p, index, filled[qf - lo], fvel[qf - lo], qf, est.frames, targets, anchors, options, cancel)
    return est, {g: _solve_gap(p, est, col_of[g.marker], targets.index(col_of[g.marker]), g, ctx.rate, options) for g in todo}


def _trace(p: Prepared, est: Estimate, frames: np.ndarray, targets: list[int], offs_by_col: dict, ctx: FillContext) -> NeighbourTrace:
    """Neighbours of each filled frame (nearest queried frame), posed in the take's coordinates."""
    nearest = np.abs(frames[:, None] - est.qframes[None]).argmin(axis=1)
    rows = est.rows[nearest]
    ci, fr = p.db.locate(rows.ravel())
    local = p.db.gather(rows, list(range(len(p.db.labels))), "pose").astype(np.float64)  # (n, k, Mdb, 3)
    for col, offs in offs_by_col.items():
        local[:, :, col] += offs[:, None]
    n, k = rows.shape
    world = denormalise(local.reshape(n, k * len(p.db.labels), 3), p.root, frames).reshape(local.shape) / p.scale
    poses = np.full((n, k, ctx.n_markers, 3), np.nan, np.float32)
    have = p.take_col >= 0
    poses[:, :, p.take_col[have]] = world[:, :, have]
    return NeighbourTrace(int(frames[0]), p.db.sources, ci.reshape(n, k).astype(np.int32), fr.reshape(n, k).astype(np.int32),
                          est.weight[nearest].astype(np.float32), poses)


def _outcomes(p, unit, todo, targets, solved, est, ctx, options, group, col_of) -> list[FillOutcome]:
    lo = int(est.frames[0])
    frames = np.arange(unit.start, unit.stop)
    offs_by_col = {}
    for g in todo:  # offsets as used, spread over the unit's frames for the stick figures
        col = col_of[g.marker]
        full = offs_by_col.setdefault(col, np.zeros((len(frames), 3)))
        full[g.start - unit.start:g.stop - unit.start] = solved[g][1]
    trace = _trace(p, est, frames, targets, offs_by_col, ctx)
    params = {"k": options.k, "w_pose": options.w_pose, "w_motion": options.w_motion, "w_smooth": options.w_smooth,
              "self_prior": options.self_prior, "database": p.db.name, "database_frames": p.db.n_frames,
              "research": int(options.extra.get("research", 0))}
    out: list[FillOutcome] = []
    for g in todo:
        x, _ = solved[g]
        world = denormalise(x[:, None], p.root, slice(g.start, g.stop))[:, 0] / p.scale
        s = targets.index(col_of[g.marker])
        spread = est.spread[g.start - lo:g.stop - lo, s] / p.scale
        a, b = g.start - unit.start, g.stop - unit.start
        tr = NeighbourTrace(g.start, trace.sources, trace.take_index[a:b], trace.frame[a:b], trace.weight[a:b], trace.poses[a:b])
        out.append(GapFill(
            g, world, METHOD, dict(params), quality=float(QUALITY_SCALE * np.sqrt(np.mean(spread ** 2))),
            quality_basis="spread of the k database neighbours around their weighted mean (RMS over the gap), "
                          "scaled by the error-to-spread ratio measured leave-one-actor-out",
            frame_cost=spread.astype(np.float64), neighbours=tr, group=group))
    return out


def run_prior(ctx: FillContext, gaps: list[Gap], options: FillOptions, progress: Progress, cancel: Cancel) -> list[FillOutcome]:
    """One outcome per gap: a ``GapFill`` from the prior, or ``Unfillable`` with the reason."""
    if not gaps:
        return []
    progress(0.0, "preparing the prior database")
    db = resolve_prior(options.prior, ctx, options)
    if cancel():
        raise Cancelled()
    try:
        prep = _prepare(ctx, db, gaps, options)
    except RootError as e:
        return [Unfillable(g, METHOD, f"cannot place the take's root ({', '.join(db.cluster)}): {e}") for g in gaps]
    units = solve_units(gaps)
    done: dict[Gap, FillOutcome] = {}
    for i, unit in enumerate(units):
        if cancel():
            raise Cancelled()
        progress(0.05 + 0.95 * i / len(units), f"prior fill: frames {unit.start}-{unit.stop} ({i + 1} of {len(units)})")
        for o in _fill_unit(prep, unit, ctx, options, cancel, f"prior-{unit.start}-{unit.stop}"):
            done[o.gap] = o
    return [done[g] for g in gaps]
