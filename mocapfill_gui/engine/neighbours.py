"""k nearest database poses on a subset of markers, via a PCA-projected kd-tree.

kd-trees lose their edge in high dimensions (DESIGN.md: 126 s for one 2 s gap on a million
102-D poses, 2.8 s after PCA to 30-D), so features are projected to ``dims`` principal
components; the tree proposes ``oversample * k`` candidates which are then re-ranked by the
exact distance on all feature markers, which costs little and removes most of the PCA error.
Indexes are cached in memory keyed by database identity and marker sets, so frames (and
fills) that share a visible set share one index.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from mocapfill_gui.engine.prior_db import PriorDatabase

PCA_DIMS = 30
PCA_SAMPLE = 20000
OVERSAMPLE = 3
WORKERS = 2
CACHE_ROWS = 4_000_000  # total indexed rows kept in the in-memory cache


class NoNeighbours(ValueError):
    """The database has no pose with all the markers this search needs."""


@dataclass
class NeighbourIndex:
    feature_cols: tuple[int, ...]  # database columns used as features
    tau: float  # seconds; velocity features are tau * velocity (0: positions only)
    rows: np.ndarray  # (N,) int64 global database rows in the tree
    mean: np.ndarray  # (D,) float32
    basis: np.ndarray  # (D, d) float32
    tree: cKDTree
    centres: np.ndarray | None = None  # (chunks, D) per-source mean feature, or None

    @property
    def size(self) -> int:
        return int(self.rows.size)

    def features(self, db: PriorDatabase, rows: np.ndarray) -> np.ndarray:
        f = gather_features(db, rows, self.feature_cols, self.tau)
        if self.centres is not None:
            f = f - self.centres[db.locate(np.ravel(rows))[0]].reshape(f.shape)
        return f

    def project(self, features: np.ndarray) -> np.ndarray:
        return (features.reshape(len(features), -1) - self.mean) @ self.basis


def eligible_rows(db: PriorDatabase, required: tuple[int, ...]) -> np.ndarray:
    """Global rows where every required marker is present."""
    parts = []
    req = np.asarray(required)
    for off, chunk in zip(db.offsets[:-1], db.chunks):
        ok = np.asarray(chunk.present[:, req]).all(axis=1)
        parts.append(np.flatnonzero(ok) + off)
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def gather_features(db: PriorDatabase, rows: np.ndarray, cols: tuple[int, ...], tau: float) -> np.ndarray:
    """(rows.shape..., D) float32 feature vectors: positions, then tau-scaled velocities."""
    pose = db.gather(rows, list(cols), "pose")
    if tau <= 0:
        return pose.reshape(np.shape(rows) + (-1,))
    vel = db.gather(rows, list(cols), "vel") * np.float32(tau)
    return np.concatenate([pose, vel], axis=-2).reshape(np.shape(rows) + (-1,))


def take_features(pose: np.ndarray, vel: np.ndarray, tau: float) -> np.ndarray:
    """The same feature layout from the take's (n, F, 3) pose and velocity."""
    if tau <= 0:
        return pose.reshape(len(pose), -1).astype(np.float32)
    return np.concatenate([pose, vel * tau], axis=1).reshape(len(pose), -1).astype(np.float32)


def _chunk_features(db: PriorDatabase, rows: np.ndarray, cols: tuple[int, ...], tau: float):
    """Yield (slice into rows, features (n, D) float32) chunk by chunk, to bound memory."""
    ci, fr = db.locate(rows)
    bounds = np.flatnonzero(np.diff(ci)) + 1
    starts = np.concatenate(([0], bounds))
    stops = np.concatenate((bounds, [len(rows)]))
    c = np.asarray(cols)
    for a, b in zip(starts, stops):
        chunk = db.chunks[ci[a]]
        for s in range(a, b, 200_000):
            e = min(b, s + 200_000)
            parts = [np.asarray(chunk.pose[fr[s:e]][:, c], np.float32)]
            if tau > 0:
                parts.append(np.asarray(chunk.vel[fr[s:e]][:, c], np.float32) * np.float32(tau))
            yield slice(s, e), np.concatenate(parts, axis=1).reshape(e - s, -1)


def build_index(db: PriorDatabase, feature_cols: tuple[int, ...], required_cols: tuple[int, ...],
                dims: int = PCA_DIMS, cancel: Callable[[], bool] | None = None, tau: float = 0.0,
                centre: bool = False) -> NeighbourIndex:
    rows = eligible_rows(db, tuple(sorted(set(feature_cols) | set(required_cols))))
    if rows.size == 0:
        raise NoNeighbours("no database pose has all the markers this fill needs")
    centres = source_centres(db, rows, feature_cols, tau) if centre else None
    sample = rows[np.linspace(0, rows.size - 1, min(rows.size, PCA_SAMPLE)).astype(np.int64)]
    xs = gather_features(db, sample, feature_cols, tau).astype(np.float64)
    if centres is not None:
        xs -= centres[db.locate(sample)[0]]
    d_full = xs.shape[1]
    mean = xs.mean(axis=0)
    dims = min(dims, d_full, len(sample))
    _, _, vt = np.linalg.svd(xs - mean, full_matrices=False)
    basis = vt[:dims].T.astype(np.float32)
    mean = mean.astype(np.float32)
    proj = np.empty((rows.size, dims), np.float32)
    for sl, feats in _chunk_features(db, rows, feature_cols, tau):
        if cancel and cancel():
            from mocapfill_gui.engine.fill_types import Cancelled

            raise Cancelled()
        if centres is not None:
            feats = feats - centres[db.locate(rows[sl.start:sl.start + 1])[0][0]]
        proj[sl] = (feats - mean) @ basis
    tree = cKDTree(proj, leafsize=32, balanced_tree=False, compact_nodes=False, copy_data=False)
    return NeighbourIndex(tuple(feature_cols), float(tau), rows, mean, basis, tree, centres)


def source_centres(db: PriorDatabase, rows: np.ndarray, cols: tuple[int, ...], tau: float) -> np.ndarray:
    """Mean feature vector of each source (over its eligible rows, subsampled)."""
    ci = db.locate(rows)[0]
    out = np.zeros((len(db.chunks), 3 * len(cols) * (2 if tau > 0 else 1)), np.float32)
    for c in np.unique(ci):
        r = rows[ci == c]
        r = r[np.linspace(0, r.size - 1, min(r.size, 2000)).astype(np.int64)]
        out[c] = gather_features(db, r, cols, tau).mean(axis=0)
    return out


class IndexCache:
    """LRU of indexes, bounded by the total number of rows they hold."""

    def __init__(self, max_rows: int = CACHE_ROWS):
        self.max_rows = max_rows
        self._items: OrderedDict[tuple, NeighbourIndex] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, db: PriorDatabase, feature_cols: tuple[int, ...], required_cols: tuple[int, ...],
            dims: int = PCA_DIMS, cancel: Callable[[], bool] | None = None, tau: float = 0.0,
            centre: bool = False) -> NeighbourIndex:
        key = (db.key(), tuple(feature_cols), tuple(sorted(set(required_cols))), dims, float(tau), centre)
        if key in self._items:
            self._items.move_to_end(key)
            self.hits += 1
            return self._items[key]
        self.misses += 1
        idx = build_index(db, feature_cols, required_cols, dims, cancel, tau, centre)
        self._items[key] = idx
        while len(self._items) > 1 and sum(i.size for i in self._items.values()) > self.max_rows:
            self._items.popitem(last=False)
        return idx

    def clear(self) -> None:
        self._items.clear()


CACHE = IndexCache()


def query(db: PriorDatabase, index: NeighbourIndex, features: np.ndarray, k: int,
          cancel: Callable[[], bool] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(distance (n, k) RMS per feature marker, global rows (n, k)) of the k nearest poses.

    ``features`` is (n, D) as made by ``take_features`` for ``index.feature_cols``.
    """
    n = len(features)
    k_eff = min(k, index.size)
    kq = min(index.size, max(k_eff, OVERSAMPLE * k_eff))
    flat = features.reshape(n, -1).astype(np.float32)
    dist = np.empty((n, k_eff), np.float64)
    rows = np.empty((n, k_eff), np.int64)
    for a in range(0, n, 64):
        if cancel and cancel():
            from mocapfill_gui.engine.fill_types import Cancelled

            raise Cancelled()
        b = min(n, a + 64)
        _, cand = index.tree.query(index.project(flat[a:b]), k=kq, workers=WORKERS)
        cand = np.asarray(cand).reshape(b - a, kq)
        grows = index.rows[cand]
        poses = index.features(db, grows)
        exact = ((poses - flat[a:b, None]) ** 2).sum(axis=2)
        order = np.argsort(exact, axis=1)[:, :k_eff]
        dist[a:b] = np.sqrt(np.take_along_axis(exact, order, axis=1) / max(flat.shape[1] / 3, 1))
        rows[a:b] = np.take_along_axis(grows, order, axis=1)
    return dist, rows


def kernel_weights(dist: np.ndarray, bandwidth: float = 1.0) -> np.ndarray:
    """Kernel-regression weights (rows sum to 1), Gaussian in the distance.

    The bandwidth scales with the nearest distance of that frame, so a frame whose best match
    is far does not collapse onto a single pose, and a close match dominates.
    """
    h = bandwidth * np.maximum(dist[:, :1], 1.0)
    w = np.exp(-0.5 * ((dist - dist[:, :1]) / h) ** 2)
    return (w / w.sum(axis=1, keepdims=True)).astype(np.float32)
