"""Spikes: a few samples where a ghost reconstruction took a marker's label, then let go.

A spike is a robust outlier of the marker's motion, confirmed by its segment. Candidates are
stretches of up to MAX_FRAMES that start and end at outliers of the marker's second differences
(against their median over the take, ``motion.py``), whose samples stand well off a smooth
bridge over them (a cubic through two samples on each side): at least MIN_OFFSET_MM, and
OFFSET_X_ACC times the marker's own typical acceleration. The segment then decides: where the
marker's partners carry it, rigidly, from its samples just before and after the stretch, the
samples must stand clearly off and the bridge close; a fast but real motion moves the segment
too, and a ghost does not. A marker whose partners cannot carry it falls back on its ties. The
best-scoring stretch of a run of outliers is taken, cut from the working track, and the rest
tested again, so a spike's neighbours are not blamed for it. The fix is a cut: the samples
become a gap for the fill; the bridge only serves the test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.check.ties import MAX_TIE_SD_MM, Ties, size_penalty, tie_cost
from mocapfill_gui.engine.classic.donors import non_collinear
from mocapfill_gui.engine.rigid_fit import rigid_fit

MAX_FRAMES = 8  # longer stretches of one marker's broken samples are not a spike
SUPPORT = 2  # samples on each side a stretch is judged from
SEGMENT_PARTNERS = 3  # markers the segment prediction rests on, at least ...
MAX_SEGMENT_PARTNERS = 8  # ... and at most, when the nearest lie in a line
MIN_OFFSET_MM = 20.0  # the samples must stand at least this far from the bridge (mean) ...
OFFSET_X_ACC = 8.0  # ... and this many times the marker's typical second difference
SEGMENT_NOISE_MM = 3.0  # how closely a segment carries its marker over a few frames
MIN_OFF_SEGMENT_MM = 10.0  # confirmed: the samples stand this far off where the segment carries the marker ...
# ... and this many times further than the bridge: injected spikes of 20-200 mm stood 9.7x or more
# (160 on the shared takes), a clean chest marker's irregular path 2x
CONFIRM_X = 4.0
MIN_TIE_GAIN = 10.0  # without a segment prediction: the ties must gain this much from the bridge
FRAME_PRICE = 2.0  # cost of cutting one more frame: the shortest explaining stretch wins


@dataclass(frozen=True)
class SpikeHypothesis:
    marker: int
    start: int
    stop: int
    score: float
    offset_mm: float  # mean distance of the samples from the bridge
    off_segment_mm: float  # mean distance of the samples from where the segment carries the marker
    bridge_off_mm: float  # ... and of the bridge from there (nan: no segment prediction)
    tie_gain: float  # tie cost of the samples minus the bridge's (where no segment prediction could be made)
    ties: int  # ties of the marker seen over the stretch

    @property
    def frames(self) -> int:
        return self.stop - self.start


def bridge(track: np.ndarray, start: int, stop: int) -> np.ndarray | None:
    """(stop - start, 3) cubic through the two samples before and the two after (None: not all seen)."""
    support = np.array([start - 2, start - 1, stop, stop + 1])
    if support[0] < 0 or support[-1] >= len(track):
        return None
    y = track[support]
    if not np.isfinite(y).all():
        return None
    t = support.astype(float)
    coef = np.polyfit(t - start, y, 3)
    at = np.arange(start, stop, dtype=float) - start
    return np.stack([np.polyval(coef[:, k], at) for k in range(3)], axis=1)


class SpikeTester:
    def __init__(self, pos: np.ndarray, ties: Ties, acc: np.ndarray):
        self.pos, self.ties, self.acc = pos, ties, acc
        self.n = pos.shape[0]

    def carried(self, m: int, start: int, stop: int) -> np.ndarray | None:
        """(stop - start, 3) where the marker's partners carry it, rigidly, from its samples just
        before and just after the stretch (blended); None with fewer than 3 partners seen throughout
        or partners in a line. Its ties first; where they are fewer than 3, the nearest markers too:
        over a few frames even a loose pair moves nearly as one body, and a poor prediction only
        makes the bridge look as far off as the samples, which confirms nothing."""
        span = np.arange(start - 1, stop + 1)
        seen = np.isfinite(self.pos[span]).all(axis=(0, 2))
        seen[m] = False
        part = self.ties.partner[m]
        ok = (part >= 0) & seen[np.maximum(part, 0)]
        cols, weight = list(part[ok]), list(1.0 / self.ties.scale[m, ok] ** 2)
        d = np.linalg.norm(self.pos[start - 1] - self.pos[start - 1, m], axis=1)
        d[~seen] = np.inf
        d[cols] = np.inf
        nearest = [int(j) for j in np.argsort(d) if np.isfinite(d[j])]
        while len(cols) < SEGMENT_PARTNERS or not non_collinear(self.pos[start - 1, cols]):
            if not nearest or len(cols) >= MAX_SEGMENT_PARTNERS:
                return None
            cols.append(nearest.pop(0))  # a knee's nearest partners lie along the leg: more until they span
            weight.append(1.0 / MAX_TIE_SD_MM**2)
        c = np.asarray(cols, dtype=np.int64)
        inner = self.pos[start:stop][:, c]
        w = np.broadcast_to(np.asarray(weight), inner.shape[:2])
        preds = []
        for border in (start - 1, stop):
            r, t = rigid_fit(np.broadcast_to(self.pos[border, c], inner.shape), inner, w)
            preds.append(np.einsum("fij,j->fi", r, self.pos[border, m]) + t)
        blend = ((np.arange(start, stop) - (start - 1)) / float(stop - start + 1))[:, None]
        return (1 - blend) * preds[0] + blend * preds[1]

    def score(self, m: int, start: int, stop: int) -> SpikeHypothesis | None:
        track = self.pos[:, m]
        new = bridge(track, start, stop)
        if new is None:
            return None
        old = track[start:stop]
        if not np.isfinite(old).all():
            return None
        frames = np.arange(start, stop)
        t = self.ties
        seen = int(np.isfinite(self.pos[frames][:, t.partner[m][t.partner[m] >= 0]]).all(axis=2).any(axis=0).sum())
        offset = float(np.linalg.norm(old - new, axis=1).mean())
        carried = self.carried(m, start, stop)
        if carried is not None:
            off = np.linalg.norm(old - carried, axis=1)
            bridge_off = np.linalg.norm(new - carried, axis=1)
            score = float((size_penalty(off / SEGMENT_NOISE_MM) - size_penalty(bridge_off / SEGMENT_NOISE_MM)).sum())
            return SpikeHypothesis(
                m, start, stop, score, offset, float(off.mean()), float(bridge_off.mean()), 0.0, seen
            )
        old_c = tie_cost(t, self.pos, m, old, frames, cost=size_penalty)
        tie_gain = float((old_c - tie_cost(t, self.pos, m, new, frames, cost=size_penalty)).sum())
        return SpikeHypothesis(m, start, stop, tie_gain, offset, float("nan"), float("nan"), tie_gain, seen)

    def candidates(self, m: int, jumps: np.ndarray) -> list[tuple[int, int]]:
        """Stretches [s, e) of at most MAX_FRAMES frames starting and ending at (or next to) one of
        the ``jumps`` whose samples stand at least MIN_OFFSET_MM (mean) from their bridge."""
        edges = np.unique(np.concatenate([jumps, jumps + 1]))
        edges = edges[(edges >= 2) & (edges <= self.n - 2)]
        s, e = np.meshgrid(edges, edges, indexing="ij")
        keep = (e > s) & (e <= s + MAX_FRAMES)
        s, e = s[keep], e[keep]
        if not s.size:
            return []
        off = mean_offsets(self.pos[:, m], s, e)
        good = off >= MIN_OFFSET_MM
        return list(zip(s[good].tolist(), e[good].tolist()))

    def best(self, m: int, jumps: np.ndarray) -> list[SpikeHypothesis]:
        """The spikes among ``candidates``, best first (less FRAME_PRICE per frame, so the shortest
        stretch that explains the samples wins). Each one taken is cut from the marker's track
        (``self.pos``) and the rest scored again: a stretch next to a spike was only judged off
        because the spike's samples held up its bridge and its segment prediction."""
        pending = [h for se in self.candidates(m, jumps) if (h := self.score(m, *se)) is not None]
        taken: list[SpikeHypothesis] = []
        while True:
            pending = [h for h in pending if _worth(h, float(self.acc[m]))]
            if not pending:
                return taken
            h = max(pending, key=lambda h: h.score - FRAME_PRICE * h.frames)
            taken.append(h)
            self.pos[h.start : h.stop, m] = np.nan
            near = [k for k in pending if k.start < h.stop + SUPPORT and h.start - SUPPORT < k.stop]
            pending = [k for k in pending if k not in near]
            pending += [k2 for k in near if (k2 := self.score(m, k.start, k.stop)) is not None]


def mean_offsets(track: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """Mean distance of the samples of each stretch [s, e) from its ``bridge`` (all stretches at once;
    0 where the support or a sample is missing)."""
    n = len(track)
    out = np.zeros(starts.size)
    for length in np.unique(stops - starts):
        sel = np.flatnonzero(stops - starts == length)
        s = starts[sel]
        support = np.stack([s - 2, s - 1, s + length, s + length + 1], axis=1)  # (K, 4)
        ok = (support[:, 0] >= 0) & (support[:, 3] < n)
        t = np.array([-2.0, -1.0, float(length), float(length + 1)])
        at = np.arange(length, dtype=float)
        lag = np.ones((length, 4))  # Lagrange weights of the cubic through the four support frames
        for j in range(4):
            for k in range(4):
                if k != j:
                    lag[:, j] *= (at - t[k]) / (t[j] - t[k])
        y = track[np.clip(support, 0, n - 1)]  # (K, 4, 3)
        fit = np.einsum("lj,kjc->klc", lag, y)
        frames = np.clip(s[:, None] + np.arange(length)[None], 0, n - 1)
        d = np.linalg.norm(track[frames] - fit, axis=2).mean(axis=1)
        out[sel] = np.where(ok & np.isfinite(d), d, 0.0)
    return out


def _worth(h: SpikeHypothesis | None, acc: float) -> bool:
    """A robust outlier of the marker's motion (its samples far from the bridge, in mm and in its own
    acceleration scale) that its segment confirms: the samples stand off where the segment carries
    the marker, and the bridge stands closer (or, without a segment prediction, the ties agree)."""
    if h is None or h.offset_mm < max(MIN_OFFSET_MM, OFFSET_X_ACC * acc):
        return False
    if np.isfinite(h.off_segment_mm):
        return h.off_segment_mm >= max(MIN_OFF_SEGMENT_MM, CONFIRM_X * h.bridge_off_mm)
    return h.ties >= 1 and h.tie_gain >= MIN_TIE_GAIN


def find_spikes(tester: SpikeTester, jumps: np.ndarray) -> list[SpikeHypothesis]:
    """Spikes of every column: stretches between outliers of its second differences, tested."""
    out = []
    for m in np.flatnonzero(jumps.any(axis=0)):
        out.extend(tester.best(int(m), np.flatnonzero(jumps[:, m])))
    return out
