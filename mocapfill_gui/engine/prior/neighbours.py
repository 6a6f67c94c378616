"""k nearest database poses on a subset of markers, via a PCA-projected kd-tree.

kd-trees lose their edge in high dimensions (126 s for one 2 s gap on a million 102-D poses,
2.8 s after PCA to 30-D; docs/methods.md), so features are projected to ``dims`` principal
components; the tree proposes ``oversample * k`` candidates which are then re-ranked by the
exact distance on all feature markers, which costs little and removes most of the PCA error.
Indexes are cached in memory keyed by database identity and marker sets, so frames (and
fills) that share a visible set share one index; the take's own frames get a separate small
index so the big one survives from one fill to the next.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from mocapfill_gui.engine.api import Cancelled, PriorTuning
from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.prior import frames
from mocapfill_gui.engine.prior.database import PriorDatabase
from mocapfill_gui.engine.prior.frames import PartFrame

PCA_DIMS = PriorTuning.pca_dims
PCA_SAMPLE = 4000
OVERSAMPLE = 3
QUERY_EPS = 1.0  # approximate kd-tree search: candidates within (1 + eps) of the true distance
WORKERS = 2
CACHE_ROWS = 2_000_000  # total tree rows kept in the in-memory cache
BODY_REF_MM = 0.0  # >0: features scaled to this body size (prior_db.body_scale); measured neutral, so off
MAX_TREE_ROWS = 250_000  # larger indexes are decimated in time to this many tree rows
FEATURE_BLOCK = 20_000  # rows projected between two cancel checks
QUERY_BLOCK = 32  # query frames between two cancel checks and progress reports


class NoNeighbours(ValueError):
    """The database has no pose with all the markers this search needs."""


@dataclass
class NeighbourIndex:
    feature_cols: tuple[int, ...]  # database columns used as features
    tau: float  # seconds; velocity features are tau * velocity (0: positions only)
    rows: np.ndarray  # (N,) int64 global rows in the tree (every ``stride``-th eligible row)
    eligible: np.ndarray  # (E,) sorted global rows that have every required marker
    stride: int  # temporal decimation of the tree; candidates are refined at full rate
    mean: np.ndarray  # (D,) float32
    basis: np.ndarray  # (D, d) float32
    tree: cKDTree
    frame: PartFrame | None = None  # features seen from a body part's root (frames.py); None: the pelvis
    placing: tuple[np.ndarray, np.ndarray] | None = None  # with ``frame``: each tree row's (rot, origin)

    @property
    def size(self) -> int:
        return int(self.eligible.size)

    def features(self, db: PriorDatabase, rows: np.ndarray) -> np.ndarray:
        placing = None
        if self.placing is not None:  # the tree rows' frames were fitted once, at the build
            flat = np.ravel(rows)
            at = np.clip(np.searchsorted(self.rows, flat), 0, self.rows.size - 1)
            known = self.rows[at] == flat
            rot = np.empty((flat.size, 3, 3), np.float32)
            tr = np.empty((flat.size, 3), np.float32)
            rot[known], tr[known] = self.placing[0][at[known]], self.placing[1][at[known]]
            if not known.all() and self.frame is not None:  # refined rows between the tree's
                anchors = db.gather(flat[~known], list(self.frame.cols), "pose")
                rot[~known], tr[~known] = frames.fit(anchors, self.frame.ref)
            placing = (rot, tr)
        return gather_features(db, rows, self.feature_cols, self.tau, self.frame, placing)

    def project(self, features: np.ndarray) -> np.ndarray:
        return (features.reshape(len(features), -1) - self.mean) @ self.basis


@dataclass
class SplitIndex:
    """An index on the saved database plus a small one on the take's own frames.

    The take's own frames change with every cut, the database does not; keeping them apart
    lets a million-frame index be reused across fills.
    """

    parts: list[NeighbourIndex]

    @property
    def feature_cols(self) -> tuple[int, ...]:
        return self.parts[0].feature_cols

    @property
    def tau(self) -> float:
        return self.parts[0].tau

    @property
    def frame(self) -> PartFrame | None:
        return self.parts[0].frame

    @property
    def size(self) -> int:
        return sum(p.size for p in self.parts)


def eligible_rows(db: PriorDatabase, required: tuple[int, ...], first_chunk: int = 0) -> np.ndarray:
    """Global rows (of chunks from ``first_chunk`` on) where every required marker is present."""
    parts = []
    req = np.asarray(required)
    for off, chunk in list(zip(db.offsets[:-1], db.chunks))[first_chunk:]:
        ok = np.asarray(chunk.present[:, req]).all(axis=1)
        parts.append(np.flatnonzero(ok) + off)
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def size_factor(body: np.ndarray | float) -> np.ndarray:
    """Feature factor bringing a body of size ``body`` mm to the reference size (1 if unknown)."""
    body = np.asarray(body, np.float32)
    if BODY_REF_MM <= 0:
        return np.ones_like(body)
    return np.where(body > 0, np.float32(BODY_REF_MM) / np.maximum(body, 1e-6), 1.0).astype(np.float32)


def gather_features(
    db: PriorDatabase,
    rows: np.ndarray,
    cols: tuple[int, ...],
    tau: float,
    frame: PartFrame | None = None,
    placing: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(rows.shape..., D) float32 feature vectors: positions, then tau-scaled velocities, seen
    from the pelvis or, with ``frame``, from a body part's root (``frames.place``).

    Each source is scaled to a reference body size, so a tall and a short actor in the
    same pose have the same features.
    """
    f = size_factor(db.row_scale(rows))[..., None, None]
    pose = db.gather(rows, list(cols), "pose")
    vel = db.gather(rows, list(cols), "vel") if tau > 0 else None
    if frame is not None:
        flat = np.ravel(rows)
        if placing is None:
            placing = frames.fit(db.gather(flat, list(frame.cols), "pose"), frame.ref)
        placed, moved = frames.apply(pose.reshape(flat.size, len(cols), 3), _flat(vel, flat.size), *placing)
        pose = placed.astype(np.float32).reshape(pose.shape)
        vel = None if moved is None else moved.astype(np.float32).reshape(pose.shape)
    pose = pose * f
    if vel is None:
        return pose.reshape(np.shape(rows) + (-1,))
    return np.concatenate([pose, vel * (f * np.float32(tau))], axis=-2).reshape(np.shape(rows) + (-1,))


def _flat(vel: np.ndarray | None, n: int) -> np.ndarray | None:
    return None if vel is None else vel.reshape(n, -1, 3)


def take_features(
    pose: np.ndarray,
    vel: np.ndarray,
    tau: float,
    body: float = 0.0,
    frame: PartFrame | None = None,
    anchors: np.ndarray | None = None,
) -> np.ndarray:
    """The same feature layout from the take's (n, F, 3) pose and velocity (body size in mm);
    with ``frame``, ``anchors`` (n, A, 3) are the take's positions of its anchor markers."""
    if frame is not None and anchors is not None:
        pose, vel = frames.place(pose, vel, anchors, frame.ref)
    f = float(size_factor(body))
    if tau <= 0:
        return (pose * f).reshape(len(pose), -1).astype(np.float32)
    return np.concatenate([pose * f, vel * (f * tau)], axis=1).reshape(len(pose), -1).astype(np.float32)


def frame_of(db: PriorDatabase, cols: tuple[int, ...]) -> PartFrame:
    """The part frame on anchor columns ``cols``: their mean shape over a sample of ``db``'s poses."""
    rows = eligible_rows(db, cols)
    if rows.size == 0:
        raise NoNeighbours("no database pose has all the anchor markers of this body part")
    sample = rows[np.unique(np.linspace(0, rows.size - 1, min(rows.size, frames.REF_SAMPLE)).astype(np.int64))]
    return PartFrame(tuple(cols), frames.reference(db.gather(sample, list(cols), "pose")))


def _chunk_features(db: PriorDatabase, rows: np.ndarray, cols: tuple[int, ...], tau: float, frame=None, placing=None):
    """Yield (slice into rows, features (n, D) float32) chunk by chunk, to bound memory; with
    ``frame``, each row's frame goes into ``placing`` (rot (n, 3, 3), origin (n, 3)) too."""
    ci, fr = db.locate(rows)
    bounds = np.flatnonzero(np.diff(ci)) + 1
    starts = np.concatenate(([0], bounds))
    stops = np.concatenate((bounds, [len(rows)]))
    c = np.asarray(cols)
    for a, b in zip(starts, stops):
        chunk = db.chunks[ci[a]]
        f = size_factor(chunk.scale)
        for s in range(a, b, FEATURE_BLOCK):
            e = min(b, s + FEATURE_BLOCK)
            pose = np.asarray(chunk.pose[fr[s:e]][:, c], np.float32)
            vel = np.asarray(chunk.vel[fr[s:e]][:, c], np.float32) if tau > 0 else None
            if frame is not None:
                anchors = np.asarray(chunk.pose[fr[s:e]][:, list(frame.cols)], np.float32)
                rot, tr = frames.fit(anchors, frame.ref)
                placing[0][s:e], placing[1][s:e] = rot, tr
                placed, moved = frames.apply(pose, vel, rot, tr)
                pose = placed.astype(np.float32)
                vel = None if moved is None else moved.astype(np.float32)
            parts = [pose * f]
            if vel is not None:
                parts.append(vel * (f * np.float32(tau)))
            yield slice(s, e), np.concatenate(parts, axis=1).reshape(e - s, -1)


def _interruptible(build: Callable[[], cKDTree], cancel: Callable[[], bool] | None) -> cKDTree:
    """Build a tree in a helper thread (cKDTree releases the GIL) and stop waiting for it on
    cancel: a 250,000-row tree takes 0.1-0.4 s and cannot check in between. A cancelled build
    finishes in the background and is dropped."""
    if cancel is None:
        return build()
    out: list = []
    worker = threading.Thread(target=lambda: out.append(build()), name="kd-tree build", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.01)
        if cancel():
            raise Cancelled()
    if not out:
        raise RuntimeError("the neighbour index could not be built")
    return out[0]


def pca_basis(centred: np.ndarray, dims: int) -> np.ndarray:
    """(D, dims) float32 principal axes of the centred sample (n, D), largest variance first.

    From the eigendecomposition of the small D x D covariance rather than an SVD of the
    whole sample: the same axes (up to sign), 15-80x faster on a 4000 x 240 sample.
    """
    cov = centred.T @ centred
    vals, vecs = np.linalg.eigh(cov)  # ascending
    order = np.argsort(vals)[::-1][:dims]
    basis = vecs[:, order]
    # a deterministic sign (largest component positive), as an SVD's would be arbitrary too
    flip = np.sign(basis[np.abs(basis).argmax(axis=0), np.arange(basis.shape[1])])
    return (basis * np.where(flip == 0, 1.0, flip)).astype(np.float32)


def build_index(
    db: PriorDatabase,
    feature_cols: tuple[int, ...],
    required_cols: tuple[int, ...],
    dims: int = PCA_DIMS,
    cancel: Callable[[], bool] | None = None,
    tau: float = 0.0,
    first_chunk: int = 0,
    progress: Callable[[float], None] | None = None,
    frame: PartFrame | None = None,
) -> NeighbourIndex:
    """A PCA kd-tree over the eligible rows; large databases are decimated in time.

    Consecutive frames at 100+ Hz are near-duplicates, so the tree holds every ``stride``-th
    eligible row (at most ``MAX_TREE_ROWS``) and ``query`` re-examines the frames around
    each candidate at full rate: build time and memory drop by the stride, accuracy hardly.
    """
    needed = set(feature_cols) | set(required_cols) | set(frame.cols if frame is not None else ())
    eligible = eligible_rows(db, tuple(sorted(needed)), first_chunk)
    if eligible.size == 0:
        raise NoNeighbours("no database pose has all the markers this fill needs")
    stride = max(1, -(-eligible.size // MAX_TREE_ROWS))
    rows = eligible[::stride]
    sample = rows[np.linspace(0, rows.size - 1, min(rows.size, PCA_SAMPLE)).astype(np.int64)]
    xs = gather_features(db, sample, feature_cols, tau, frame).astype(np.float64)
    mean = xs.mean(axis=0)
    dims = min(dims, xs.shape[1], len(sample))
    basis = pca_basis(xs - mean, dims)
    mean = mean.astype(np.float32)
    proj = np.empty((rows.size, dims), np.float32)
    placing = (np.empty((rows.size, 3, 3), np.float32), np.empty((rows.size, 3), np.float32)) if frame else None
    for sl, feats in _chunk_features(db, rows, feature_cols, tau, frame, placing):
        if cancel and cancel():
            raise Cancelled()
        proj[sl] = (feats - mean) @ basis
        if progress is not None:  # the tree takes about as long as the projection
            progress(0.5 * sl.stop / rows.size)
    tree = _interruptible(
        lambda: cKDTree(proj, leafsize=32, balanced_tree=False, compact_nodes=False, copy_data=False), cancel
    )
    if progress is not None:
        progress(1.0)
    return NeighbourIndex(tuple(feature_cols), float(tau), rows, eligible, stride, mean, basis, tree, frame, placing)


class IndexCache:
    """LRU of indexes, bounded by the total number of tree rows they hold; safe across threads."""

    def __init__(self, max_rows: int = CACHE_ROWS):
        self._cache: BuildCache[tuple, NeighbourIndex] = BuildCache(
            max_weight=max_rows, weight=lambda i: int(i.rows.size)
        )
        self._frames: BuildCache[tuple, PartFrame] = BuildCache(max_items=64)

    @property
    def hits(self) -> int:
        return self._cache.hits

    @property
    def misses(self) -> int:
        return self._cache.misses

    def get(
        self,
        db: PriorDatabase,
        feature_cols: tuple[int, ...],
        required_cols: tuple[int, ...],
        dims: int = PCA_DIMS,
        cancel: Callable[[], bool] | None = None,
        tau: float = 0.0,
        progress: Callable[[float], None] | None = None,
        frame_cols: tuple[int, ...] = (),
    ) -> SplitIndex:
        """Index of ``db``; a view with one extra chunk reuses its base database's index.

        ``progress(fraction)`` hears about builds (a cached index reports nothing). With
        ``frame_cols``, the features are seen from the frame of those anchor markers (``frames``),
        its reference shape the base database's, so both parts of the index share it."""
        base = db.base if db.base is not None and len(db.chunks) == len(db.base.chunks) + 1 else None
        frame = None
        if frame_cols:
            owner = base if base is not None and base.n_frames else db
            frame = self._frames.get((owner.key(), tuple(frame_cols)), lambda: frame_of(owner, tuple(frame_cols)))
        parts = []
        # the base database dwarfs the extra chunk: it gets most of the reported fraction
        share = 0.9 if base is not None and base.n_frames else 0.0
        base_progress = (lambda f: progress(share * f)) if progress is not None else None
        rest_progress = (lambda f: progress(share + (1 - share) * f)) if progress is not None else None
        if base is not None and base.n_frames:
            try:
                parts.append(self._get(base, feature_cols, required_cols, dims, cancel, tau, 0, base_progress, frame))
            except NoNeighbours:
                pass
        first = len(base.chunks) if base is not None else 0
        try:
            parts.append(self._get(db, feature_cols, required_cols, dims, cancel, tau, first, rest_progress, frame))
        except NoNeighbours:
            if not parts:
                raise
        return SplitIndex(parts)

    def _get(
        self, db, feature_cols, required_cols, dims, cancel, tau, first_chunk, progress=None, frame=None
    ) -> NeighbourIndex:
        key = (db.key(), tuple(feature_cols), tuple(sorted(set(required_cols))), dims, float(tau), first_chunk)
        if frame is not None:
            key += frame.key()
        return self._cache.get(
            key,
            lambda: build_index(db, feature_cols, required_cols, dims, cancel, tau, first_chunk, progress, frame),
            cancel=cancel,
        )

    def clear(self) -> None:
        self._cache.clear()
        self._frames.clear()


CACHE = IndexCache()


def _refine(db: PriorDatabase, index: NeighbourIndex, cand: np.ndarray) -> np.ndarray:
    """Candidates plus the eligible frames around each within the stride (same source); -1 if not."""
    if index.stride == 1:
        return cand
    d = np.arange(-(index.stride - 1), index.stride)
    rows = (cand[..., None] + d).reshape(cand.shape[0], -1)
    pos = np.clip(np.searchsorted(index.eligible, rows), 0, index.eligible.size - 1)
    ok = index.eligible[pos] == rows
    same = db.locate(np.clip(rows, 0, db.n_frames - 1).ravel())[0].reshape(rows.shape)
    ok &= same == np.repeat(db.locate(cand.ravel())[0].reshape(cand.shape), len(d), axis=1)
    return np.where(ok, rows, -1)


@dataclass
class Window:
    """Take features at frame offsets around each query frame, for sequence matching."""

    offsets: np.ndarray  # (W,) int frame offsets, e.g. [-20, -10, 10, 20]
    features: np.ndarray  # (n, W, D) float32, NaN where the take has no such frame


def _shifted_valid(
    db: PriorDatabase, index: NeighbourIndex, rows: np.ndarray, shift: int
) -> tuple[np.ndarray, np.ndarray]:
    moved = rows + shift
    pos = np.clip(np.searchsorted(index.eligible, moved), 0, index.eligible.size - 1)
    ok = (index.eligible[pos] == moved) & (rows >= 0)
    same = db.locate(np.clip(moved, 0, db.n_frames - 1).ravel())[0].reshape(rows.shape)
    ok &= same == db.locate(np.clip(rows, 0, db.n_frames - 1).ravel())[0].reshape(rows.shape)
    return np.where(ok, moved, index.eligible[0]), ok


def _exact(
    db: PriorDatabase, index: NeighbourIndex, rows: np.ndarray, flat: np.ndarray, window: Window | None
) -> tuple[np.ndarray, np.ndarray]:
    """Squared feature distances of candidate rows (-1 and repeats get inf).

    With a window, the distance is averaged over the frames around the query too, so a
    candidate must match the motion, not just one pose.
    """
    rows = np.sort(rows, axis=1)
    bad = rows < 0
    bad[:, 1:] |= rows[:, 1:] == rows[:, :-1]
    safe = np.where(bad, index.eligible[0], rows)
    exact = ((index.features(db, safe) - flat[:, None]) ** 2).sum(axis=2)
    if window is not None:
        total, count = exact.copy(), np.ones(exact.shape)
        for j, shift in enumerate(window.offsets):
            wf = window.features[:, j]
            have = np.isfinite(wf).all(axis=1)
            if not have.any():
                continue
            moved, ok = _shifted_valid(db, index, safe, int(shift))
            d = ((index.features(db, moved) - np.nan_to_num(wf)[:, None]) ** 2).sum(axis=2)
            ok &= have[:, None]
            # a candidate whose take ends inside the window pays its centre distance there
            total += np.where(ok, d, exact)
            count += 1
        exact = total / count
    exact[bad] = np.inf
    return exact, safe


def _query_part(
    db: PriorDatabase, index: NeighbourIndex, flat: np.ndarray, k: int, window: Window | None
) -> tuple[np.ndarray, np.ndarray]:
    """Tree candidates ranked exactly; the best k are then refined at full frame rate."""
    kq = min(index.rows.size, max(k, OVERSAMPLE * k))
    _, cand = index.tree.query(index.project(flat), k=kq, eps=QUERY_EPS, workers=WORKERS)
    exact, rows = _exact(db, index, index.rows[np.asarray(cand).reshape(len(flat), kq)], flat, window)
    if index.stride == 1:
        return exact, rows
    best = np.take_along_axis(rows, np.argsort(exact, axis=1)[:, :k], axis=1)
    return _exact(db, index, _refine(db, index, best), flat, window)


def query(
    db: PriorDatabase,
    index: SplitIndex,
    features: np.ndarray,
    k: int,
    cancel: Callable[[], bool] | None = None,
    window: Window | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(distance (n, k) RMS per feature marker, global rows (n, k)) of the k nearest poses.

    ``features`` is (n, D) as made by ``take_features`` for ``index.feature_cols``. The trees
    propose candidates in PCA space; they are ranked by the exact (windowed) distance.
    ``progress(done, n)`` hears after every block of query frames.
    """
    n = len(features)
    k_eff = min(k, index.size)
    flat = features.reshape(n, -1).astype(np.float32)
    dist = np.empty((n, k_eff), np.float64)
    rows = np.empty((n, k_eff), np.int64)
    for a in range(0, n, QUERY_BLOCK):
        if cancel and cancel():
            raise Cancelled()
        if progress is not None:
            progress(a, n)
        b = min(n, a + QUERY_BLOCK)
        win = Window(window.offsets, window.features[a:b]) if window is not None else None
        found = [_query_part(db, part, flat[a:b], k_eff, win) for part in index.parts]
        exact = np.concatenate([f[0] for f in found], axis=1)
        cand = np.concatenate([f[1] for f in found], axis=1)
        order = np.argsort(exact, axis=1)[:, :k_eff]
        dist[a:b] = np.sqrt(np.take_along_axis(exact, order, axis=1) / max(flat.shape[1] / 3, 1))
        rows[a:b] = np.take_along_axis(cand, order, axis=1)
    if progress is not None:
        progress(n, n)
    return dist, rows


def kernel_weights(dist: np.ndarray, bandwidth: float = 1.0) -> np.ndarray:
    """Kernel-regression weights (rows sum to 1), Gaussian in the distance.

    The bandwidth scales with the nearest distance of that frame, so a frame whose best match
    is far does not collapse onto a single pose, and a close match dominates.
    """
    h = bandwidth * np.maximum(dist[:, :1], 1.0)
    w = np.exp(-0.5 * ((dist - dist[:, :1]) / h) ** 2)
    return (w / w.sum(axis=1, keepdims=True)).astype(np.float32)
