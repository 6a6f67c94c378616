"""The neighbours behind a prior fill, as the review shows them: which database frames, their
weights, and their poses in the take's coordinates (made at once or when first asked).
"""

from __future__ import annotations

import uuid

import numpy as np

from mocapfill_gui.engine.api import FillContext, NeighbourTrace, PoseBlock
from mocapfill_gui.engine.prior.database import PriorDatabase
from mocapfill_gui.engine.prior.estimate import Estimate, Prepared

POSE_CHUNK = 512


def pose(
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
        world = (np.einsum("fij,fkmj->fkmi", rot[a:b], local) + org[a:b, None, None]) / np.float32(scale)
        poses[a:b, :, take_col[have]] = world[:, :, have]
    return poses


class Later:
    """The poses of one solve, made on each call (``FillOptions.pose_later``) and never kept, so a
    fill holds only what posing needs: the rows, offsets and root frames of the solve's own frames
    (about 0.3 KB per frame against 16 KB posed) and the database (alive anyway while its fills
    are). Each call gives the same block under the same key."""

    def __init__(self, start: int, *args) -> None:
        self.start, self.args = start, args
        self.key = uuid.uuid4().hex[:16]

    def __call__(self) -> PoseBlock:
        return PoseBlock(self.start, pose(*self.args), self.key)


def trace(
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
            posing = Later(a, *args)
        else:
            poses = pose(*args)
    return NeighbourTrace(
        a,
        p.db.sources,
        ci.reshape(n, k).astype(np.int32),
        fr.reshape(n, k).astype(np.int32),
        est.weight[nearest].astype(np.float32),
        poses,
        posing=posing,
    )
