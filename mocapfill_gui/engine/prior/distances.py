"""What the take's visible frames say about marker-to-marker distances: a soft skeleton.

A marker keeps nearly constant distances to the markers on its own segment and, across a
joint marker, to those of the adjacent segment (wrist to elbow is the forearm's length).
Those pairs are found without knowing the marker set: for each marker, the partners whose
distance varies least over the frames where both are seen. Their mean and spread (robust:
from the 16th-84th percentiles, floored for skin motion) let the solver keep a filled hand
at its forearm's length from the elbow, and markers filled together at their distances from
each other, instead of drifting through the averaged neighbour poses.

Measured on benchmarks/accuracy.py (prior, 9 cases a row, leave-one-actor-out): with every run
held, lone markers gained (one marker 0.25/1/2/4 s: 16.0/20.1/43.5/49.0 -> 10.8/10.1/25.4/21.9
mm at weight 3) but whole body parts lost 1-3 mm (both arms 4 s 196.4 -> 199.7): where the
whole segment is hidden the neighbours' mean, shrunk by their disagreement, is the lower-error
guess, and pushing it out to the learned lengths moves it further from the truth. So a run is
held only while its own segment is in view (``MIN_HELD``); then body-part rows are unchanged to
the last digit and lone markers gain (15.8/16.5/42.7/22.4 mm at the default weight 10).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.prior.synthesis import Pairs

PARTNERS = 6  # distance constraints per filled marker
MIN_SD_MM = 1.5  # skin and marker wobble: no distance is trusted more than this
MAX_RELATIVE_SD = 0.1  # pairs whose distance varies more than this share of its mean are no constraint
BAND = 1.0  # a pair that is not rigid costs nothing within BAND x (sd - RIGID_SD_MM) of its median
RIGID_SD_MM = 3.0  # pairs varying less are on one segment: pulled to their median distance
MIN_SPREAD_MM = 1.0  # neighbours never count as more certain than this ...
MAX_SPREAD_MM = 20.0  # ... nor less: a whole limb's spread would make its skeleton rigid (measured)
MIN_COMMON_FRAMES = 20  # frames in which both markers must be seen to learn their distance
SAMPLE_FRAMES = 2000
# beyond this many markers each one's partners are looked for among its nearest this many only
# (every marker of the marker sets in use): among all, learning cost the square of the markers
MAX_CANDIDATES = 64
NEAR_FRAMES = 50  # frames on which the nearest are found
# a run is held by the skeleton only if at least MIN_HELD partners this rigid (sd, mm) are seen in
# half its frames: a marker whose segment is still in view. A body part hidden as a whole keeps
# its neighbour-mean pose, which is the lower-error estimate there (measured, module docstring).
MIN_HELD = 2
ANCHOR_SD_MM = 6.0


@dataclass
class DistanceModel:
    """For each database column, its partners with the distance's mean and spread (mm)."""

    partners: dict[int, list[tuple[int, float, float]]]  # column -> (partner, median, sd)

    def pairs_for(self, col: int) -> list[tuple[int, float, float]]:
        return self.partners.get(col, [])


LEARN_BLOCK_BYTES = 32 * 2**20  # per (columns, M, frames) block of distances learned at once
PERCENTILES = np.array([16.0, 50.0, 84.0])


def learn(local: np.ndarray, cols: list[int], partners: int = PARTNERS) -> DistanceModel:
    """Partners of each of ``cols`` from the visible samples of ``local`` (frames, M, 3), in mm."""
    n = len(local)
    if n == 0 or not cols:
        return DistanceModel({})
    frames = local[np.unique(np.linspace(0, n - 1, min(n, SAMPLE_FRAMES)).astype(int))]
    f_n, m = frames.shape[:2]
    if m > MAX_CANDIDATES:
        return _learn_near(frames, cols, partners)
    step = max(1, LEARN_BLOCK_BYTES // max(1, 8 * 3 * f_n * m))
    by_coord = np.ascontiguousarray(frames.transpose(2, 1, 0))  # (3, M, F): frames last, for the sort
    out: dict[int, list[tuple[int, float, float]]] = {}
    for at in range(0, len(cols), step):
        block = list(cols[at : at + step])
        d = _distances(by_coord, block)  # (C, M, F)
        count = np.isfinite(d).sum(axis=-1)
        lo, mid, hi = _nan_percentiles(d, count)
        sd = np.maximum(0.5 * (hi - lo), MIN_SD_MM)
        with np.errstate(invalid="ignore"):
            good = (count >= MIN_COMMON_FRAMES) & np.isfinite(mid) & (mid > 0) & (sd <= MAX_RELATIVE_SD * mid)
        for i, c in enumerate(block):
            ok = good[i].copy()
            ok[c] = False
            cand = np.flatnonzero(ok)
            best = cand[np.argsort(sd[i, cand], kind="stable")][:partners]
            out[c] = [(int(j), float(mid[i, j]), float(sd[i, j])) for j in best]
    return DistanceModel(out)


def _learn_near(frames: np.ndarray, cols: list[int], partners: int) -> DistanceModel:
    """``learn`` on a wide take: each column's partners among its ``MAX_CANDIDATES`` nearest
    markers (median distance over a few frames), as ``learn`` finds them among all."""
    few = frames[np.unique(np.linspace(0, len(frames) - 1, min(len(frames), NEAR_FRAMES)).astype(int))]
    by_coord = np.ascontiguousarray(frames.transpose(2, 1, 0))  # (3, M, F)
    out: dict[int, list[tuple[int, float, float]]] = {}
    for c in cols:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a marker never seen with c: all NaN
            near = np.nanmedian(np.linalg.norm(few - few[:, c : c + 1], axis=2), axis=0)
        near[c] = np.inf
        near[~np.isfinite(near)] = np.inf
        cand = np.sort(np.argsort(near, kind="stable")[:MAX_CANDIDATES])
        sub = np.ascontiguousarray(by_coord[:, np.concatenate(([c], cand))])
        d = _distances(sub, [0])  # (1, K + 1, F)
        count = np.isfinite(d).sum(axis=-1)
        lo, mid, hi = _nan_percentiles(d, count)
        sd = np.maximum(0.5 * (hi - lo), MIN_SD_MM)
        with np.errstate(invalid="ignore"):
            good = (count >= MIN_COMMON_FRAMES) & np.isfinite(mid) & (mid > 0) & (sd <= MAX_RELATIVE_SD * mid)
        ok = good[0, 1:]
        pick = np.flatnonzero(ok)
        best = pick[np.argsort(sd[0, 1:][pick], kind="stable")][:partners]
        out[c] = [(int(cand[j]), float(mid[0, 1 + j]), float(sd[0, 1 + j])) for j in best]
    return DistanceModel(out)


def _distances(by_coord: np.ndarray, cols: list[int]) -> np.ndarray:
    """(C, M, F) distance of each of ``cols`` to every marker, per frame, from (3, M, F) positions.

    The same sums as ``np.linalg.norm(..., axis=-1)`` over the coordinates (x^2 + y^2, then + z^2),
    so the same bits, without the (F, C, M, 3) temporary and its short-axis reduction."""
    diff = by_coord[0][None] - by_coord[0][cols][:, None]
    sq = diff * diff
    for k in (1, 2):
        diff = by_coord[k][None] - by_coord[k][cols][:, None]
        sq += diff * diff
    return np.sqrt(sq)


def _nan_percentiles(d: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``np.nanpercentile(d, PERCENTILES, axis=-1)`` to the bit, for all slices at once.

    numpy computes a NaN-aware percentile one 1-D slice at a time in Python
    (``apply_along_axis``), which was most of the cost of learning partners; this sorts every
    slice in one call (NaN last) and interpolates between the same order statistics with
    numpy's own formula (``_lerp``). NaN where a slice has no finite value."""
    srt = np.sort(d, axis=-1)
    q = np.true_divide(PERCENTILES, 100)
    res = np.full((len(q),) + d.shape[:-1], np.nan)
    have = count > 0
    n = count[have]
    cols = srt[have]  # (K, F)
    for i, qi in enumerate(q):
        virtual = (n - 1) * qi
        prev = np.floor(virtual)
        above = virtual >= n - 1
        last = (n - 1).astype(np.intp)
        lo_i = np.where(above, last, prev.astype(np.intp))
        hi_i = np.where(above, last, prev.astype(np.intp) + 1)
        gamma = virtual - np.where(above, -1.0, prev)
        a = np.take_along_axis(cols, lo_i[:, None], axis=1)[:, 0]
        b = np.take_along_axis(cols, hi_i[:, None], axis=1)[:, 0]
        diff = b - a
        val = a + diff * gamma
        far = gamma >= 0.5
        val[far] = (b - diff * (1 - gamma))[far]
        res[i][have] = val
    return res


def unit_pairs(
    model: DistanceModel,
    local: np.ndarray,
    runs: list[tuple[Gap, int, np.ndarray]],
    weight: float,
) -> Pairs | None:
    """Constraints of a solve unit: every run's marker against its partners, frame by frame.

    ``runs`` are (gap, database column, (frames,) neighbour spread) in solve order; ``local``
    has every requested gap hidden. A partner seen in a frame is fixed there; one filled in
    the same unit at that frame moves with the solve; otherwise the pair is left out there.

    Each pair's weight is ``weight x spread^2 / sd^2``, with ``spread`` the run's third entry
    (the neighbours' disagreement in mm, per frame, clipped to MIN/MAX_SPREAD_MM): the pose
    target and the distance then count by how uncertain each is, so ``weight`` = 1 trusts both
    alike. Where the neighbours agree (a repeated motion) the pose wins; where they disagree,
    the skeleton does.
    """
    if weight <= 0:
        return None
    offsets = np.cumsum([0] + [g.frames for g, _, _ in runs])
    moving: dict[int, list[tuple[int, int, int]]] = {}  # column -> (start, stop, offset) of its runs
    for (g, col, _), off in zip(runs, offsets[:-1]):
        moving.setdefault(col, []).append((g.start, g.stop, int(off)))
    a_parts, b_parts, fixed_parts, low_parts, high_parts, w_parts = [], [], [], [], [], []
    for (g, col, spread), off in zip(runs, offsets[:-1]):
        scale = weight * np.clip(np.asarray(spread, float), MIN_SPREAD_MM, MAX_SPREAD_MM) ** 2
        frames = np.arange(g.start, g.stop)
        held = [
            j
            for j, _, sd in model.pairs_for(col)
            if sd <= ANCHOR_SD_MM and np.isfinite(local[frames, j]).all(axis=1).mean() >= 0.5
        ]
        if len(held) < MIN_HELD:  # its whole segment is hidden: no skeleton for this run
            continue
        for partner, mean, sd in model.pairs_for(col):
            b = np.full(frames.size, -1)
            for start, stop, poff in moving.get(partner, []):
                inside = (frames >= start) & (frames < stop)
                b[inside] = poff + frames[inside] - start
            fixed = local[frames, partner]
            seen = np.isfinite(fixed).all(axis=1)
            use = seen | (b >= 0)
            if not use.any():
                continue
            if partner < col and any(j == col for j, _, _ in model.pairs_for(partner)):
                use &= b < 0  # a pair of two filled markers enters once
            a_parts.append(off + np.flatnonzero(use))
            b_parts.append(np.where(seen[use], -1, b[use]))
            fixed_parts.append(np.where(seen[use, None], fixed[use], 0.0))
            band = BAND * max(0.0, sd - RIGID_SD_MM)
            low_parts.append(np.full(int(use.sum()), mean - band))
            high_parts.append(np.full(int(use.sum()), mean + band))
            w_parts.append(scale[use] / sd**2)
    if not a_parts:
        return None
    return Pairs(
        np.concatenate(a_parts),
        np.concatenate(b_parts),
        np.concatenate(fixed_parts),
        np.concatenate(low_parts),
        np.concatenate(high_parts),
        np.concatenate(w_parts),
    )
