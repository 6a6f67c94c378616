"""Kernel-regression pose and velocity targets from database neighbours.

The take is seen in database columns and root-local millimetres (``Prepared``). Each
neighbour is rigidly moved onto the query's *anchor* markers (the visible markers most
rigidly tied to the missing ones, e.g. the upper trunk for an arm) before averaging: that
removes what the root alone cannot, such as a different spine bend in the neighbour.
Two search modes: an index on exactly the markers visible throughout a solve unit, or one
shared all-marker index queried with the hidden samples interpolated (for the many small
units of a take with scattered gaps, where building an index per unit would cost too much).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from mocapfill_gui.engine.api import Cancel, FillOptions
from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.prior import neighbours as nb
from mocapfill_gui.engine.prior.database import PriorDatabase
from mocapfill_gui.engine.prior.normalise import RootFrames
from mocapfill_gui.engine.rigid_fit import rigid_fit

MAX_QUERIES = 90  # neighbour queries per unit-specific search; frames between are interpolated
SHARED_STRIDE = 8  # query every n-th frame in the shared search


@dataclass
class Prepared:
    """The take in database columns and root-local millimetres."""

    db: PriorDatabase
    scale: float  # take units -> mm
    take_col: np.ndarray  # (Mdb,) take marker index per database column, -1 if absent
    root: RootFrames
    local: np.ndarray  # (frames, Mdb, 3) with every requested gap hidden
    vel: np.ndarray  # (frames, Mdb, 3) root-local velocity, mm/s
    rate: float
    body: float = 0.0  # the take's body scale in mm (prior_db.body_scale)
    _imputed: tuple | None = field(default=None, repr=False)
    _known: np.ndarray | None = field(default=None, repr=False)

    def known(self) -> np.ndarray:
        """(frames, Mdb) bool: where a marker's pose and velocity are both known."""
        if self._known is None:
            self._known = np.isfinite(self.local).all(axis=2) & np.isfinite(self.vel).all(axis=2)
        return self._known

    def seen_cols(self) -> list[int]:
        """Database columns the take has data for somewhere."""
        return [j for j in range(self.local.shape[1]) if np.isfinite(self.local[:, j]).all(axis=1).any()]

    def imputed(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose and velocity with every hidden sample linearly interpolated in time."""
        if self._imputed is None:
            filled = self.local.copy()
            t = np.arange(len(filled))
            for j in self.seen_cols():
                ok = np.isfinite(filled[:, j]).all(axis=1)
                if not ok.all():
                    for c in range(3):
                        filled[~ok, j, c] = np.interp(t[~ok], t[ok], filled[ok, j, c])
            vel = np.gradient(filled, 1.0 / self.rate, axis=0) if len(t) >= 3 else np.zeros_like(filled)
            self._imputed = (filled, vel)
        return self._imputed


@dataclass
class Estimate:
    frames: np.ndarray  # (n,) consecutive take frames covered
    pose: np.ndarray  # (n, S, 3) kernel mean of the target markers, root-local mm
    vel: np.ndarray  # (n, S, 3) mm/s
    spread: np.ndarray  # (n, S) weighted RMS distance of neighbours from their mean
    qframes: np.ndarray  # (nq,) frames actually queried
    rows: np.ndarray  # (nq, k) global database rows
    weight: np.ndarray  # (nq, k)


def pca_dims(db: PriorDatabase, options: FillOptions) -> int:
    """PCA dimensions of the search features."""
    return int(options.prior_tuning.pca_dims)


def tau(options: FillOptions) -> float:
    return float(options.prior_tuning.tau)


def _interp_rows(known: np.ndarray, values: np.ndarray, frames: np.ndarray) -> np.ndarray:
    flat = values.reshape(len(values), -1)
    out = np.empty((len(frames), flat.shape[1]), np.float64)
    for j in range(flat.shape[1]):
        out[:, j] = np.interp(frames, known, flat[:, j])
    return out.reshape((len(frames),) + values.shape[1:])


_RIGIDITY: BuildCache[tuple, np.ndarray] = BuildCache(max_items=4)
# distance sums per chunk and sampled frames: variants of one take (auto's test rounds) differ
# only in the take's own chunk, so the database's share of the sample is summed once
_RIGIDITY_PARTS: BuildCache[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = BuildCache(max_items=64)


DISTANCE_BLOCK_BYTES = 32 * 2**20  # per (frames, M, M) temporary of the distance sums


def _distance_sums(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sum, sum of squares and count of every marker-to-marker distance over poses (n, M, 3).

    In blocks of frames, so the (frames, M, M) temporaries stay small on wide takes (1000 sampled
    frames of 287 markers were 660 MB each, five of them alive at once). Each block's sums start
    from the running ones (the first row of the reduction), and numpy reduces over frames one
    frame after the other, so the sums are those of one reduction over all frames, to the bit."""
    n, m = pose.shape[:2]
    step = max(1, DISTANCE_BLOCK_BYTES // max(1, 8 * m * m))

    def block(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sq = np.einsum("fmc,fmc->fm", p, p)
        d = np.sqrt(np.maximum(sq[:, :, None] + sq[:, None] - 2 * np.einsum("fmc,fnc->fmn", p, p), 0.0))
        ok = np.isfinite(d)
        return np.where(ok, d, 0.0), ok

    d, ok = block(pose[:step])
    s1, s2, count = d.sum(axis=0), (d * d).sum(axis=0), ok.sum(axis=0)
    for lo in range(step, n, step):
        d, ok = block(pose[lo : lo + step])
        s1 = np.concatenate((s1[None], d)).sum(axis=0)
        s2 = np.concatenate((s2[None], d * d)).sum(axis=0)
        count = count + ok.sum(axis=0)
    return s1, s2, count


def _chunk_sums(chunk, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return _distance_sums(np.asarray(chunk.pose[frames], np.float64))


def rigidity(db: PriorDatabase) -> np.ndarray:
    """(M, M) std of every marker-to-marker distance over a sample of database poses."""

    def build() -> np.ndarray:
        n = db.n_frames
        rows = np.linspace(0, n - 1, min(n, 1000)).astype(np.int64)
        ci, fr = db.locate(rows)
        m = len(db.labels)
        s1, s2, count = np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m))
        for c in np.unique(ci):
            chunk, frames = db.chunks[c], fr[ci == c]
            key = (chunk.name, chunk.sha256, chunk.n_frames, m, frames.tobytes())
            part = _RIGIDITY_PARTS.get(key, partial(_chunk_sums, chunk, frames))
            s1, s2, count = s1 + part[0], s2 + part[1], count + part[2]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = s1 / count
            std = np.sqrt(np.maximum(s2 / count - mean * mean, 0.0))
        return np.where(np.isfinite(std) & (count > 0), std, np.inf)

    return _RIGIDITY.get(db.key(), build)


# beyond this many database columns the table is made per target column, as asked: the whole
# (M, M) table cost the square of the markers per database (300 markers: 5.7 s for each test
# round's), while a fill asks for the columns of its gaps' markers only
WIDE_COLUMNS = 64
_RIGIDITY_COLUMNS: BuildCache[tuple, np.ndarray] = BuildCache(max_items=8192)
COLUMN_BLOCK = 8  # target columns whose distances are made at once


def rigidity_columns(db: PriorDatabase, targets: list[int]) -> np.ndarray:
    """(M, T) ``rigidity(db)[:, targets]``; on a wide database made (and cached) per column."""
    if len(db.labels) <= WIDE_COLUMNS:
        return rigidity(db)[:, targets]
    key = db.key()
    todo = [t for t in dict.fromkeys(targets) if (key, t) not in _RIGIDITY_COLUMNS]
    for at in range(0, len(todo), COLUMN_BLOCK):
        block = todo[at : at + COLUMN_BLOCK]
        for t, col in zip(block, _column_stds(db, block).T):
            _RIGIDITY_COLUMNS.get((key, t), partial(np.asarray, col))
    return np.stack([_RIGIDITY_COLUMNS.get((key, t), partial(_column_std, db, t)) for t in targets], axis=1)


def _column_std(db: PriorDatabase, target: int) -> np.ndarray:
    return _column_stds(db, [target])[:, 0]


def _column_stds(db: PriorDatabase, targets: list[int]) -> np.ndarray:
    """(M, T) std of each marker's distance to each of ``targets`` over ``rigidity``'s sample."""
    n = db.n_frames
    rows = np.linspace(0, n - 1, min(n, 1000)).astype(np.int64)
    ci, fr = db.locate(rows)
    m, t = len(db.labels), np.asarray(targets)
    s1, s2, count = np.zeros((m, len(t))), np.zeros((m, len(t))), np.zeros((m, len(t)))
    for c in np.unique(ci):
        pose = np.asarray(db.chunks[c].pose[fr[ci == c]], np.float64)  # (n, M, 3)
        d = np.sqrt(((pose[:, :, None] - pose[:, None, t]) ** 2).sum(axis=3))  # (n, M, T)
        ok = np.isfinite(d)
        d = np.where(ok, d, 0.0)
        s1, s2, count = s1 + d.sum(axis=0), s2 + (d * d).sum(axis=0), count + ok.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / count
        std = np.sqrt(np.maximum(s2 / count - mean * mean, 0.0))
    return np.where(np.isfinite(std) & (count > 0), std, np.inf)


def anchor_markers(db: PriorDatabase, candidates: list[int], targets: list[int], n: int) -> list[int]:
    """The ``n`` candidates whose distance to the nearest target varies least in the database.

    So a leg gets the pelvis rather than the other knee, and an arm the upper trunk.
    """
    if not candidates:
        return []
    spread = rigidity_columns(db, targets)[candidates].min(axis=1)
    return [candidates[i] for i in np.argsort(spread, kind="stable")[:n]]


def regress(
    p: Prepared,
    rows: np.ndarray,
    w: np.ndarray,
    query_pose: np.ndarray,
    qframes: np.ndarray,
    frames: np.ndarray,
    targets: list[int],
    anchors: list[int],
    options: FillOptions,
) -> Estimate:
    """Weighted mean of the aligned neighbours' target markers, interpolated to ``frames``."""
    # neighbours of another body size are scaled to the take's before anything else
    size = (nb.size_factor(p.db.row_scale(rows)) / nb.size_factor(p.body)).astype(np.float64)[..., None, None]
    tp = p.db.gather(rows, targets, "pose").astype(np.float64) * size  # (nq, k, S, 3)
    tv = p.db.gather(rows, targets, "vel").astype(np.float64) * size
    mode = options.prior_tuning.align
    if mode != "none" and anchors:
        nq, k = rows.shape
        ap = (p.db.gather(rows, anchors, "pose").astype(np.float64) * size).reshape(nq * k, len(anchors), 3)
        aq = np.repeat(query_pose[:, anchors], k, axis=0)
        if mode == "rigid" and len(anchors) >= 3:
            rot, tr = rigid_fit(ap, aq)
        else:
            rot = np.broadcast_to(np.eye(3), (nq * k, 3, 3))
            tr = (aq - ap).mean(axis=1)
        tp = (np.einsum("bij,bsj->bsi", rot, tp.reshape(nq * k, -1, 3)) + tr[:, None]).reshape(tp.shape)
        tv = np.einsum("bij,bsj->bsi", rot, tv.reshape(nq * k, -1, 3)).reshape(tv.shape)
    mean = np.einsum("qk,qksc->qsc", w, tp)
    vel = np.einsum("qk,qksc->qsc", w, tv)
    spread = np.sqrt(np.einsum("qk,qks->qs", w, ((tp - mean[:, None]) ** 2).sum(axis=3)))
    return Estimate(
        frames,
        _interp_rows(qframes, mean, frames),
        _interp_rows(qframes, vel, frames),
        _interp_rows(qframes, spread, frames),
        qframes,
        rows,
        w,
    )


def search(
    p: Prepared,
    index: nb.SplitIndex,
    pose: np.ndarray,
    vel: np.ndarray,
    options: FillOptions,
    cancel: Cancel,
    frames: np.ndarray | None = None,
    source: tuple[np.ndarray, np.ndarray] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(rows, weights) of the k nearest poses for each (n, Mdb, 3) query pose (seen from the
    pelvis or from the index's part frame, ``frames``).

    Given the query ``frames`` and the take arrays they come from (``source`` = pose, vel of
    the whole take), candidates are ranked on a window of frames around each query.
    """
    feats = list(index.feature_cols)
    frame = index.frame
    anchor_cols = list(frame.cols) if frame is not None else []

    def features(pose_: np.ndarray, vel_: np.ndarray) -> np.ndarray:
        anchors = pose_[:, anchor_cols] if frame is not None else None
        return nb.take_features(pose_[:, feats], vel_[:, feats], index.tau, p.body, frame, anchors)

    window = None
    offs = [int(round(o * p.rate)) for o in options.prior_tuning.window_s]
    if frames is not None and source is not None and offs:
        src_pose, src_vel = source
        at = frames[:, None] + np.array(offs)[None]
        inside = (at >= 0) & (at < len(src_pose))
        at = np.clip(at, 0, len(src_pose) - 1)
        wf = features(src_pose[at.ravel()], src_vel[at.ravel()])
        wf = wf.reshape(len(frames), len(offs), -1)
        wf[~inside] = np.nan
        window = nb.Window(np.array(offs), wf)
    dist, rows = nb.query(p.db, index, features(pose, vel), options.k, cancel, window, progress)
    return rows, nb.kernel_weights(dist, float(options.prior_tuning.bandwidth))


def unit_query_frames(lo: int, usable: np.ndarray) -> np.ndarray:
    cand = np.flatnonzero(usable) + lo
    if cand.size <= MAX_QUERIES:
        return cand
    return cand[np.unique(np.linspace(0, cand.size - 1, MAX_QUERIES).round().astype(int))]


class SharedSearch:
    """One all-marker index for the whole fill; neighbours cached per queried frame."""

    def __init__(
        self, p: Prepared, options: FillOptions, cancel: Cancel, progress: Callable[[float], None] | None = None
    ):
        self.p, self.options, self.cancel = p, options, cancel
        self.cols = p.seen_cols()
        self.index = nb.CACHE.get(
            p.db,
            tuple(self.cols),
            tuple(self.cols),
            cancel=cancel,
            tau=tau(options),
            dims=pca_dims(p.db, options),
            progress=progress,
        )
        self.rows: dict[int, np.ndarray] = {}
        self.weights: dict[int, np.ndarray] = {}

    def prefetch(self, windows: list[tuple[int, int]], progress: Callable[[int, int], None] | None = None) -> None:
        """Query, in one batch, every frame the given windows will ask for."""
        need = sorted({f for a, b in windows for f in self.frames_for(a, b)} - self.rows.keys())
        if not need:
            return
        pose, vel = self.p.imputed()
        rows, w = search(
            self.p, self.index, pose[need], vel[need], self.options, self.cancel, np.array(need), (pose, vel), progress
        )
        for i, f in enumerate(need):
            self.rows[f], self.weights[f] = rows[i], w[i]

    def frames_for(self, a: int, b: int) -> list[int]:
        """Grid frames (multiples of the stride) covering a..b, one beyond each end if there is one.

        A shared grid makes windows of neighbouring gaps reuse each other's queries.
        """
        first = (a // SHARED_STRIDE) * SHARED_STRIDE
        last = min(-(-(b - 1) // SHARED_STRIDE) * SHARED_STRIDE, len(self.p.local) - 1)
        grid = list(range(first, last + 1, SHARED_STRIDE))
        return grid if grid and grid[-1] >= b - 1 else grid + [b - 1]

    def estimate(self, a: int, b: int, targets: list[int], anchors: list[int]) -> Estimate:
        qf = np.array(self.frames_for(a, b))
        self.prefetch([(a, b)])
        rows = np.stack([self.rows[f] for f in qf])
        w = np.stack([self.weights[f] for f in qf])
        return regress(self.p, rows, w, self.p.imputed()[0][qf], qf, np.arange(a, b), targets, anchors, self.options)
