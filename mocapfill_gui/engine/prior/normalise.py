"""A common root for every pose: position and full 3-D orientation of a rigid marker cluster.

Poses of different takes (and of different moments of one take) only become comparable once
the global placement is taken out. The root comes from a cluster of markers that move
rigidly together (the pelvis on the CMU set). Orientation is a full rotation, fitted with
Kabsch to the cluster's mean shape, so acrobatics with the body upside down are handled
like upright frames. Frames where fewer than three cluster markers are visible get a root
interpolated in time (slerp for the rotation) from the frames around them.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.clusters import CMU_PELVIS, PREFERRED_CLUSTERS, RootError, find_root_cluster
from mocapfill_gui.engine.rigid_fit import rigid_fit

__all__ = [
    "CMU_PELVIS",
    "PREFERRED_CLUSTERS",
    "RootError",
    "RootFrames",
    "denormalise",
    "find_root_cluster",
    "normalise",
    "take_root",
]


@dataclass
class RootFrames:
    """Per-frame root transform: world = rotation @ local + origin."""

    rotation: np.ndarray  # (frames, 3, 3)
    origin: np.ndarray  # (frames, 3)
    measured: np.ndarray  # (frames,) bool, False where the root was interpolated

    def __len__(self) -> int:
        return int(self.origin.shape[0])


# bounded in bytes too: a 120k-frame take's root is 12.5 MB, and sixteen of them were a
# tenth of the 2 GB a long take may use (benchmarks/long_take.py)
ROOTS_BYTES = 48 * 2**20
_ROOTS: BuildCache[tuple, RootFrames] = BuildCache(
    max_items=16, max_weight=ROOTS_BYTES, weight=lambda r: r.rotation.nbytes + r.origin.nbytes + r.measured.nbytes
)


def _canonical_axes(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A frame fixed to the cluster by its marker order: x from marker 0 to 1, y towards 2.

    Because the order follows the labels, takes of different actors get the same anatomical
    axes (on the CMU pelvis: x to the right, y backwards, z = x cross y).
    """
    centre = shape.mean(axis=0)
    x = shape[1] - shape[0]
    x /= np.linalg.norm(x)
    y = shape[2] - shape[0]
    y = y - x * (x @ y)
    y /= np.linalg.norm(y)
    return centre, np.stack([x, y, np.cross(x, y)], axis=1)


def cluster_shape(positions: np.ndarray, cluster_idx: list[int]) -> np.ndarray:
    """The cluster's mean shape (c, 3), expressed in its own canonical axes.

    Procrustes mean over frames with the whole cluster visible, three passes.
    """
    sub = positions[:, cluster_idx]
    full = np.isfinite(sub).all(axis=(1, 2))
    if full.sum() < 1:
        raise RootError("the root cluster is never fully visible")
    frames = sub[full]
    if len(frames) > 2000:
        frames = frames[np.linspace(0, len(frames) - 1, 2000).astype(int)]
    ref = frames[0] - frames[0].mean(axis=0)
    ones = np.ones(frames.shape[:2])
    for _ in range(3):
        rot, t = rigid_fit(ref, frames, ones)
        local = np.einsum("fji,fcj->fci", rot, frames - t[:, None])
        ref = local.mean(axis=0)
    centre, axes = _canonical_axes(ref)
    return (ref - centre) @ axes


def root_frames(positions: np.ndarray, cluster_idx: list[int], shape: np.ndarray) -> RootFrames:
    """Fit the cluster shape to every frame; interpolate frames with < 3 visible cluster markers."""
    obs = positions[:, cluster_idx]
    vis = np.isfinite(obs).all(axis=2)
    ok = vis.sum(axis=1) >= 3
    n = positions.shape[0]
    if not ok.any():
        raise RootError("fewer than three root-cluster markers are visible in every frame")
    rot = np.empty((n, 3, 3))
    org = np.empty((n, 3))
    rot[ok], org[ok] = rigid_fit(shape, obs[ok], vis[ok].astype(float))
    if not ok.all():
        good = np.flatnonzero(ok)
        bad = np.flatnonzero(~ok)
        for c in range(3):
            org[bad, c] = np.interp(bad, good, org[good, c])
        if len(good) == 1:
            rot[bad] = rot[good[0]]
        else:
            slerp = Slerp(good, Rotation.from_matrix(rot[good]))
            rot[bad] = slerp(np.clip(bad, good[0], good[-1])).as_matrix()
    return RootFrames(rot, org, ok)


def normalise(positions: np.ndarray, root: RootFrames) -> np.ndarray:
    """World (frames, markers, 3) -> root-local coordinates."""
    return np.einsum("fji,fmj->fmi", root.rotation, positions - root.origin[:, None])


def denormalise(local: np.ndarray, root: RootFrames, frames: np.ndarray | slice | None = None) -> np.ndarray:
    """Root-local (n, markers, 3) -> world, with the root of ``frames`` (default: all)."""
    rot = root.rotation if frames is None else root.rotation[frames]
    org = root.origin if frames is None else root.origin[frames]
    return np.einsum("fij,fmj->fmi", rot, local) + org[:, None]


def take_root(
    positions: np.ndarray, labels: list[str], cluster: tuple[str, ...] | None = None
) -> tuple[tuple[str, ...], RootFrames]:
    """Root cluster and per-frame root of one take (the cluster is found if not given)."""
    cluster = cluster or find_root_cluster(positions, labels)
    missing = [c for c in cluster if c not in labels]
    if missing:
        raise RootError(f"root-cluster markers {', '.join(missing)} are not in the take")
    idx = [labels.index(c) for c in cluster]
    sub = np.ascontiguousarray(positions[:, idx], dtype=np.float64)
    # the root depends on the cluster's samples alone: auto's test rounds, which hide other
    # markers, and the prior's two views of one take (its own frames, the take to fill) share it
    key = (hashlib.blake2b(sub.tobytes(), digest_size=16).hexdigest(), sub.shape)
    return cluster, _ROOTS.get(
        key, lambda: _frozen(root_frames(sub, list(range(len(idx))), cluster_shape(sub, list(range(len(idx))))))
    )


def _frozen(root: RootFrames) -> RootFrames:
    for a in (root.rotation, root.origin, root.measured):
        a.setflags(write=False)
    return root
