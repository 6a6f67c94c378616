"""Which database poses made a prior fill, and their poses placed in the take for the 3-D view.

A trace names, per filled frame, the k neighbours (source take, frame, weight). Their poses in
the take's coordinates cost 16 KB a frame at k = 32 and are made only where wanted: now, or
(``FillOptions.pose_later``) on each call of ``NeighbourTrace.posed``, one block per solve under
one key, shared by its gaps.
"""

from __future__ import annotations

import uuid
from dataclasses import replace

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillContext, GapFill, NeighbourTrace, PoseBlock
from mocapfill_gui.engine.fill_meta import Family, MethodRef, PriorParams
from mocapfill_gui.engine.prior import quality
from mocapfill_gui.engine.prior.database import PriorDatabase
from mocapfill_gui.engine.prior.estimate import Estimate, Prepared
from mocapfill_gui.engine.prior.normalise import denormalise

METHOD = "prior"

POSE_CHUNK = 512


def pose_neighbours(
    db: PriorDatabase,
    rows: np.ndarray,
    offs_by_col: dict[int, np.ndarray],
    rot: np.ndarray,
    org: np.ndarray,
    scale: float,
    take_col: np.ndarray,
    n_markers: int,
) -> np.ndarray:
    """(n, k, markers, 3) float32: the neighbour poses of ``rows`` in the take's coordinates.

    Made ``POSE_CHUNK`` frames at a time: a whole solve's float64 intermediates were four times
    its poses (600 MB at once for a 9,000-frame solve)."""
    n, k = rows.shape
    poses = np.full((n, k, n_markers, 3), np.nan, np.float32)
    have = take_col >= 0
    cols = list(range(len(db.labels)))
    for a in range(0, n, POSE_CHUNK):
        b = min(a + POSE_CHUNK, n)
        local = db.gather(rows[a:b], cols, "pose")  # (b - a, k, Mdb, 3) float32
        for col, offs in offs_by_col.items():
            local[:, :, col] += offs[a:b, None].astype(np.float32)
        # rot @ x for every neighbour and marker, as batched products (an einsum took 5x as long)
        world = (local @ np.swapaxes(rot[a:b], 1, 2)[:, None] + org[a:b, None, None]) / np.float32(scale)
        poses[a:b, :, take_col[have]] = world[:, :, have]
    return poses


class LaterPoses:
    """The poses of one solve, made on each call (``FillOptions.pose_later``) and never kept, so a
    fill holds only what posing needs: the rows, offsets and root frames of the solve's own frames
    (about 0.3 KB per frame against 16 KB posed) and the database (alive anyway while its fills
    are). Each call gives the same block under the same key."""

    def __init__(self, start: int, *args) -> None:
        self.start, self.args = start, args
        self.key = uuid.uuid4().hex[:16]

    def __call__(self) -> PoseBlock:
        return PoseBlock(self.start, pose_neighbours(*self.args), self.key)


def neighbour_trace(
    p: Prepared,
    est: Estimate,
    a: int,
    b: int,
    offs_by_col: dict[int, np.ndarray],
    ctx: FillContext,
    posed: bool,
    later: bool = False,
) -> NeighbourTrace:
    """Neighbours of frames a..b (nearest queried frame); ``posed``: also their poses in the take's
    coordinates, made now or, with ``later``, when first asked (``NeighbourTrace.posed``)."""
    frames = np.arange(a, b)
    nearest = np.abs(frames[:, None] - est.qframes[None]).argmin(axis=1)
    rows = est.rows[nearest]
    ci, fr = p.db.locate(rows.ravel())
    n, k = rows.shape
    poses, posing = None, None
    if posed:
        rot = p.root.rotation[frames].astype(np.float32)
        org = p.root.origin[frames].astype(np.float32)
        args = (p.db, rows, offs_by_col, rot, org, p.scale, p.take_col, ctx.n_markers)
        if later:
            posing = LaterPoses(a, *args)
        else:
            poses = pose_neighbours(*args)
    return NeighbourTrace(
        a,
        p.db.sources,
        ci.reshape(n, k).astype(np.int32),
        fr.reshape(n, k).astype(np.int32),
        est.weight[nearest].astype(np.float32),
        poses,
        posing=posing,
    )


def gap_fill(
    p: Prepared,
    g: Gap,
    x: np.ndarray,
    est: Estimate,
    s: int,
    trace: NeighbourTrace | None,
    params: PriorParams,
    group: str,
) -> GapFill:
    world = denormalise(x[:, None], p.root, slice(g.start, g.stop))[:, 0] / p.scale
    lo = int(est.frames[0])
    spread = est.spread[g.start - lo : g.stop - lo, s] / p.scale
    col = int(np.flatnonzero(p.take_col == g.marker)[0])
    n = len(p.local)  # the two border frames only: a whole-take look per gap made long takes quadratic
    has_before = g.start > 0 and bool(np.isfinite(p.local[g.start - 1, col]).all())
    has_after = g.stop < n and bool(np.isfinite(p.local[g.stop, col]).all())
    q = quality.expected_error(spread, params.k, has_before, has_after, p.rate)
    return GapFill(
        g,
        world,
        MethodRef.of(METHOD, Family.PRIOR),
        replace(params, quality_spread=q, two_borders=has_before and has_after),
        quality=q,
        quality_basis=quality.SPREAD_BASIS,
        frame_cost=spread.astype(np.float64),
        neighbours=trace,
        group=group,
    )
