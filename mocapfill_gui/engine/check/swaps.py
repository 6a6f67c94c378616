"""Label swaps: two markers that exchanged identities over a stretch, tested as a hypothesis by its cost.

If A and B swapped over [t0, t1), A's samples there sit where B's ties want B and the other way
round: their ties break together at t0 and mend together at t1, and both trajectories jump at
the two ends. The hypothesis "exchange A and B over [t0, t1)" is scored by how much cheaper it
makes the take: per frame, the tie cost of the samples where they are minus their cost
exchanged, plus, at each end, the cost of the jumps there minus that of the exchanged
trajectories. The best stretch of a pair is the maximum-sum segment of those terms (one pass);
a swap is reported where that gain is large. No threshold on one signal decides: a pair whose
ties break for skin reasons is not mended by exchanging it, and two markers crossing each other
do not jump.

Only pairs of one actor whose ties break (or trajectories jump) in the same frames are tried,
each over the frames where they do, with a margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.check.motion import jump_cost
from mocapfill_gui.engine.check.ties import Ties, penalty

MAX_PAIR_MM = 500.0  # markers further apart than this in the frames tried do not swap
MARGIN_FRAMES = 60  # frames tried beyond a stretch of shared suspicion on each side (windows that meet merge)
MIN_FRAMES = 2  # a shorter exchange is a spike, not a swap
REPORT_SCORE = 40.0  # a swap is reported when exchanging saves at least this much cost
END_SLACK = 3.0  # an end may cost this much more exchanged (two markers swapping as they pass close)


@dataclass(frozen=True)
class SwapHypothesis:
    a: int  # columns of the actor's positions
    b: int
    start: int
    stop: int
    score: float
    tie_gain: float  # part of ``score`` from the ties over the stretch
    jump_gain: float  # part from the jumps at the two ends
    end_gains: tuple[float, float]  # the jump part at t0 and at t1 (0 where a sample there is missing)
    mended: int  # frames of the stretch in which exchanging lowers the tie cost
    jump_mm: float  # mean size of the jumps at the two ends (mm)


@dataclass(frozen=True)
class Window:
    """A pair suspected together, the frames to try (``lo:hi``) and those where both are suspected."""

    a: int
    b: int
    lo: int
    hi: int
    shared: np.ndarray


def candidate_windows(suspect: np.ndarray, pos: np.ndarray) -> list[Window]:
    """Pairs of columns suspected in the same frames, each stretch of shared suspicion widened by
    MARGIN_FRAMES on both sides (stretches whose windows meet are one), the markers close enough to
    swap in some frame where both are suspected."""
    n = suspect.shape[0]
    f, m = np.nonzero(suspect)  # row-major: by frame, then marker
    starts = np.searchsorted(f, np.arange(n + 1))
    rows = []
    for frame in np.flatnonzero(np.diff(starts) >= 2):
        ms = m[starts[frame] : starts[frame + 1]]
        i, j = np.triu_indices(ms.size, 1)
        rows.append(np.stack([ms[i], ms[j], np.full(i.size, frame)], axis=1))
    if not rows:
        return []
    t = np.concatenate(rows)
    t = t[np.lexsort((t[:, 2], t[:, 1], t[:, 0]))]
    new_pair = np.concatenate(([True], (t[1:, 0] != t[:-1, 0]) | (t[1:, 1] != t[:-1, 1])))
    far = np.concatenate(([True], t[1:, 2] - t[:-1, 2] > 2 * MARGIN_FRAMES))
    cut = np.flatnonzero(new_pair | far)
    d = np.linalg.norm(pos[t[:, 2], t[:, 0]] - pos[t[:, 2], t[:, 1]], axis=1)  # where both are suspected
    near = np.minimum.reduceat(np.where(np.isfinite(d), d, np.inf), cut) <= MAX_PAIR_MM
    out = []
    for k0, k1 in zip(cut[near], np.append(cut[1:], len(t))[near]):
        shared = t[k0:k1, 2]
        lo, hi = max(0, int(shared[0]) - MARGIN_FRAMES), min(n, int(shared[-1]) + 1 + MARGIN_FRAMES)
        out.append(Window(int(t[k0, 0]), int(t[k0, 1]), lo, hi, shared))
    return out


class SwapTester:
    """The terms of the swap hypothesis for pairs of one actor's markers (positions in mm).

    Every term is computed for rows of (A, B, frame) at once, so a take's hundreds of pairs that
    are suspected together are screened in one pass (``promising``)."""

    def __init__(self, pos: np.ndarray, ties: Ties, acc: np.ndarray):
        self.pos, self.ties, self.acc = pos, ties, acc
        self.n = pos.shape[0]

    def _cost(self, m: np.ndarray, x: np.ndarray, f: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Tie cost of markers ``m`` standing at ``x`` at frames ``f``, the pair (a, b) left out of
        their ties (their distance is the same exchanged); 0 where ``x`` is missing."""
        part = self.ties.partner[m]  # (R, P)
        use = (part >= 0) & (part != a[:, None]) & (part != b[:, None])
        q = self.pos[f[:, None], np.where(use, part, 0)]  # (R, P, 3)
        d = np.sqrt(((q - x[:, None]) ** 2).sum(axis=2))
        z = np.where(use, (d - self.ties.median[m]) / self.ties.scale[m], np.nan)
        return np.where(np.isfinite(x).all(axis=1), penalty(z).sum(axis=1), 0.0)

    def rows_gain(self, a: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Per row: tie cost of A and B where they are minus exchanged (positive: the exchange fits)."""
        p = self.pos
        xa, xb = p[f, a], p[f, b]
        keep = self._cost(a, xa, f, a, b) + self._cost(b, xb, f, a, b)
        return keep - (self._cost(a, xb, f, a, b) + self._cost(b, xa, f, a, b))

    def rows_boundary(self, a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Per row: jump cost where nothing is exchanged minus where the exchange starts (or ends)
        between frames t - 1 and t: the two second differences around the cut of each trajectory.
        0 at a cut too near the take's ends, and where a sample it needs is missing."""
        ok = (t >= 2) & (t <= self.n - 2)
        t = np.where(ok, t, 2)
        p, acc = self.pos, self.acc

        def jumps(first: np.ndarray, then: np.ndarray, scale: np.ndarray) -> np.ndarray:
            a1 = p[t, then] - 2 * p[t - 1, first] + p[t - 2, first]
            a2 = p[t + 1, then] - 2 * p[t, then] + p[t - 1, first]
            return jump_cost(a1, scale) + jump_cost(a2, scale)

        keep = jumps(a, a, acc[a]) + jumps(b, b, acc[b])
        gain = keep - (jumps(a, b, acc[a]) + jumps(b, a, acc[b]))
        return np.where(ok, gain, 0.0)

    def frame_gain(self, a: int, b: int, frames: np.ndarray) -> np.ndarray:
        ones = np.ones(frames.size, dtype=np.int64)
        return self.rows_gain(a * ones, b * ones, frames)

    def boundary_gain(self, a: int, b: int, cuts: np.ndarray) -> np.ndarray:
        ones = np.ones(cuts.size, dtype=np.int64)
        return self.rows_boundary(a * ones, b * ones, cuts)

    def promising(self, windows: list[Window]) -> np.ndarray:
        """(len(windows),) worth the full test: over the frames where both are suspected, exchanging
        them lowers the tie cost, or at one of those frames an exchange would remove jumps. Most
        pairs suspected together are a broken tie's two ends, which exchanging does not mend."""
        if not windows:
            return np.zeros(0, dtype=bool)
        owner = np.concatenate([np.full(w.shared.size, k) for k, w in enumerate(windows)])
        f = np.concatenate([w.shared for w in windows])
        a = np.concatenate([np.full(w.shared.size, w.a) for w in windows])
        b = np.concatenate([np.full(w.shared.size, w.b) for w in windows])
        tie = np.bincount(owner, weights=self.rows_gain(a, b, f), minlength=len(windows))
        jumps = np.zeros(len(windows))
        for shift in (0, 1):  # the exchange may start at the suspected frame or the one after
            np.maximum.at(jumps, owner, self.rows_boundary(a, b, f + shift))
        return (tie > 0) | (jumps > 0)

    def best(self, a: int, b: int, lo: int, hi: int) -> SwapHypothesis | None:
        """The best exchange of A and B within frames ``lo:hi``: the stretch [t0, t1) maximising
        boundary(t0) + sum of frame gains + boundary(t1)."""
        frames = np.arange(lo, hi)
        if frames.size < MIN_FRAMES:
            return None
        g = self.frame_gain(a, b, frames)
        cuts = np.arange(lo, hi + 1)
        bnd = self.boundary_gain(a, b, cuts)
        s = np.concatenate(([0.0], np.cumsum(g)))  # s[k] = gain of frames lo .. lo + k - 1
        lead = bnd - s  # value of opening the stretch at cut k
        best_open = np.maximum.accumulate(lead)
        arg_open = _running_argmax(lead)
        close = s + bnd
        # a stretch [k0, k1) needs k1 >= k0 + MIN_FRAMES: compare each close with the opens before it
        total = np.full(cuts.size, -np.inf)
        total[MIN_FRAMES:] = close[MIN_FRAMES:] + best_open[:-MIN_FRAMES]
        k1 = int(np.argmax(total))
        if not np.isfinite(total[k1]):
            return None
        k0 = int(arg_open[k1 - MIN_FRAMES])
        t0, t1 = lo + k0, lo + k1
        tie_gain = float(s[k1] - s[k0])
        jumps = self._jump_mm(a, b, np.array([t0, t1]))
        ends = (float(bnd[k0]), float(bnd[k1]))
        mended = int((g[k0:k1] > 0).sum())
        return SwapHypothesis(a, b, t0, t1, float(total[k1]), tie_gain, sum(ends), ends, mended, jumps)

    def grown(self, a: int, b: int, lo: int, hi: int) -> SwapHypothesis | None:
        """``best`` in ``lo:hi``, the window widened (doubling) on a side the best stretch reaches, so
        a swap that lasts longer than the window is found whole."""
        while True:
            h = self.best(a, b, lo, hi)
            if h is None:
                return None
            grow_lo = h.start == lo and lo > 0
            grow_hi = h.stop == hi and hi < self.n
            if not (grow_lo or grow_hi):
                return h
            width = hi - lo
            lo = max(0, lo - width) if grow_lo else lo
            hi = min(self.n, hi + width) if grow_hi else hi

    def _jump_mm(self, a: int, b: int, cuts: np.ndarray) -> float:
        """Mean step of A's trajectory at the ends of the stretch (mm), where it is seen on both sides."""
        p = self.pos[:, a]
        ok = (cuts >= 1) & (cuts < self.n)
        steps = np.linalg.norm(p[cuts[ok]] - p[cuts[ok] - 1], axis=1)
        steps = steps[np.isfinite(steps)]
        return float(steps.mean()) if steps.size else float("nan")


def _running_argmax(v: np.ndarray) -> np.ndarray:
    """Index of the running maximum of ``v`` (the first where tied)."""
    idx = np.arange(v.size)
    is_new = np.concatenate(([True], v[1:] > np.maximum.accumulate(v)[:-1]))
    return np.maximum.accumulate(np.where(is_new, idx, 0))


def find_swaps(tester: SwapTester, suspect: np.ndarray) -> list[SwapHypothesis]:
    """The swaps worth reporting, best first, each tested on the take with the better ones undone.

    One swap also breaks the ties of the markers around it, and on a symmetric segment (a head's
    four markers form a rectangle) exchanging another pair can mend as many ties. So the best
    hypothesis is taken, its exchange applied to ``tester.pos``, and every other one overlapping it
    is scored again on the result: one that only explained the same broken ties no longer gains.
    ``tester.pos`` ends with every reported swap exchanged back.
    """
    pending: list[tuple[SwapHypothesis, tuple[int, int]]] = []
    windows = candidate_windows(suspect, tester.pos)
    for w, keep in zip(windows, tester.promising(windows)):
        if not keep:
            continue
        h = tester.grown(w.a, w.b, w.lo, w.hi)
        if _worth(h):
            assert h is not None
            pending.append((h, (w.lo, w.hi)))
    taken: list[SwapHypothesis] = []
    while pending:
        pending.sort(key=lambda hw: -hw[0].score)
        h, _ = pending.pop(0)
        taken.append(h)
        p = tester.pos
        p[h.start : h.stop, [h.a, h.b]] = p[h.start : h.stop, [h.b, h.a]]
        rescored = []
        for k, (lo, hi) in pending:
            if k.start < h.stop + MARGIN_FRAMES and h.start - MARGIN_FRAMES < k.stop:
                k2 = tester.grown(k.a, k.b, lo, hi)
                if not _worth(k2):
                    continue
                assert k2 is not None
                k = k2
            rescored.append((k, (lo, hi)))
        pending = rescored
    return taken


def _worth(h: SwapHypothesis | None) -> bool:
    """Enough gain, and no end that speaks against it: a swap makes both trajectories jump at its
    ends, so an end where exchanging would add a jump is no end of a swap (an end next to a gap or
    the take's edge says nothing)."""
    return h is not None and h.score >= REPORT_SCORE and min(h.end_gains) >= -END_SLACK
