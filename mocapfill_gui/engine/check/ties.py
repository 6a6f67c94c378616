"""Rigid ties of one actor's markers, learned from the take itself, and what a position costs against them.

A marker keeps nearly constant distances to the markers of its own segment (and, loosely, of
the next one). The pairs and their spread are learned per actor by the prior's distance model
(``engine/prior/distances.learn``: the partners whose distance varies least, median and 16-84 %
spread), which is robust to the few per cent of frames a fault touches. Every question the
check asks -- is this sample where its segment says, would the other marker's sample fit here
better -- is answered with one cost: a sum over the marker's ties of a robust penalty of how far
the distance strays from its median, in units of the tie's spread. The penalty grows like the
logarithm of a squared deviation, so skin motion's heavy tails and one faulty partner cost
little, and a sample that breaks every tie costs a lot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.prior.distances import learn

PARTNERS = 8  # ties learned per marker
MAX_TIE_SD_MM = 15.0  # looser pairs than this are no tie (a swap 5 cm apart must still show)
TIE_SCALE_FLOOR_MM = 2.0  # skin and marker wobble: no tie is trusted more than this
PENALTY_Z = 3.0  # a deviation of this many spreads costs log(2)


@dataclass
class Ties:
    """Ties of the columns ``0..C-1`` of one actor's positions (mm)."""

    partner: np.ndarray  # (C, P) partner column, -1 where the marker has fewer ties
    median: np.ndarray  # (C, P) mm
    scale: np.ndarray  # (C, P) mm


def learn_ties(pos_mm: np.ndarray, partners: int = PARTNERS) -> Ties:
    """Ties of every column of ``pos_mm`` (frames, C, 3)."""
    c = pos_mm.shape[1]
    model = learn(pos_mm, list(range(c)), partners=partners)
    partner = np.full((c, partners), -1, dtype=np.int64)
    median = np.full((c, partners), np.nan)
    scale = np.full((c, partners), np.inf)
    for i in range(c):
        pairs = [(j, m, s) for j, m, s in model.pairs_for(i) if s <= MAX_TIE_SD_MM]
        for k, (j, m, s) in enumerate(pairs[:partners]):
            partner[i, k], median[i, k], scale[i, k] = j, m, max(s, TIE_SCALE_FLOOR_MM)
    return Ties(partner, median, scale)


def penalty(z: np.ndarray) -> np.ndarray:
    """The robust cost of deviations ``z`` (in spreads); NaN (no tie seen) costs nothing."""
    out = np.log1p((z / PENALTY_Z) ** 2)
    return np.where(np.isfinite(out), out, 0.0)


def size_penalty(z: np.ndarray) -> np.ndarray:
    """A cost that grows with the size of a deviation (quadratic near 0, linear beyond PENALTY_Z):
    for tests over a few frames, where a 10 cm spike must count for more than a 3 cm one."""
    out = PENALTY_Z**2 * (np.sqrt(1.0 + (z / PENALTY_Z) ** 2) - 1.0)
    return np.where(np.isfinite(out), out, 0.0)


def tie_z(ties: Ties, pos: np.ndarray, i: int, x: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """(len(frames), P) deviation, in spreads, of positions ``x`` (len(frames), 3) from marker ``i``'s
    tie distances to its partners at ``frames``; NaN where a partner is unseen."""
    part = ties.partner[i]
    ok = part >= 0
    z = np.full((len(frames), part.size), np.nan)
    if not ok.any():
        return z
    cols = part[ok]
    d = np.linalg.norm(pos[frames][:, cols] - x[:, None, :], axis=2)
    z[:, ok] = (d - ties.median[i, ok]) / ties.scale[i, ok]
    return z


def tie_cost(
    ties: Ties,
    pos: np.ndarray,
    i: int,
    x: np.ndarray,
    frames: np.ndarray,
    cost=penalty,
) -> np.ndarray:
    """(len(frames),) cost of marker ``i`` standing at ``x`` at ``frames`` (0 where ``x`` is missing)."""
    c = cost(tie_z(ties, pos, i, x, frames)).sum(axis=1)
    return np.where(np.isfinite(x).all(axis=1), c, 0.0)


BLOCK_BYTES = 16 * 2**20  # per block of frames in ``broken_ties``


def broken_ties(ties: Ties, pos: np.ndarray, mean_limit: float, one_z: float) -> np.ndarray:
    """(frames, C) True where a marker's ties break: the mean penalty over the ties it has in view
    exceeds ``mean_limit``, or one tie strays beyond ``one_z`` spreads. In blocks of frames and in
    single precision (only a threshold is asked), so a long, wide take needs no (frames, C, P, 3)
    temporary."""
    f_n, c = pos.shape[:2]
    part = ties.partner
    has = part >= 0
    idx = np.where(has, part, 0)
    med = np.where(has, ties.median, np.nan).astype(np.float32)
    scale = np.where(has, ties.scale, np.inf).astype(np.float32)
    p32 = pos.astype(np.float32)
    out = np.zeros((f_n, c), dtype=bool)
    step = max(1, BLOCK_BYTES // max(1, 4 * 4 * c * part.shape[1]))
    for a in range(0, f_n, step):
        p = p32[a : a + step]
        sq = np.zeros((len(p), c, part.shape[1]), dtype=np.float32)
        for k in range(3):
            diff = p[:, idx, k] - p[:, :, None, k]
            sq += diff * diff
        z = (np.sqrt(sq) - med) / scale
        seen = np.isfinite(z)
        n = seen.sum(axis=2)
        cost = np.log1p(np.square(np.where(seen, z, 0) / np.float32(PENALTY_Z))).sum(axis=2)
        far = (np.abs(np.where(seen, z, 0)) > one_z).any(axis=2)
        out[a : a + step] = ((cost > mean_limit * np.maximum(n, 1)) & (n > 0)) | far
    return out
