"""Model averaging in ``auto`` (after Tits, Tilmanne & Dutoit 2018, PLoS ONE 13(7) e0199744,
"MocapRecovery"): several candidate fills of a group blended, weighted by how well each did.

Auto already knows, per group, each method's errors in its local tests and its own estimate
(``scores.combined``). Methods within ``WITHIN`` x the best score may join; weights are
proportional to 1 / score^2 (inverse variance: a method twice as wrong still gets a fifth of
the weight, and its errors, largely independent of the best method's, partly cancel); a clearly
worse one gets weight 0. The blends of the best two, three, ... of those (best first) are each
scored on the same test stretches (the same weights applied to each method's test fills) with
the weighted mean of the members' own estimates (the error of a blend is at most that, by
convexity); the lowest is one more candidate, and it replaces the best single method only
where its score is lower.

Measured on benchmarks/accuracy.py (--cases 3; and on 36 cases a row for the lone-marker rows):
with WITHIN 1.5 and only the blend of all within it, the prior, 1.5-2.5x worse than rigid on a
lone marker, was left out where inverse-variance weights give it 0.2-0.3 and the blend is 30-40 %
better than rigid alone; and a weak third member could make the blend test worse than the best
single method, losing the good pair as well. With WITHIN 3 and the nested blends: one marker
1 s 8.6 -> 6.7 mm, 4 s 13.7 -> 13.1, 0.25 s 3.0 -> 2.6, scattered 35.9 -> 35.6.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.fill_meta import BLEND

WITHIN = 3.0  # a method scoring worse than this x the best gets weight 0
# groups of more gaps than this are not blended: measured on benchmarks/accuracy.py (9 cases a
# row), blending body parts made auto worse (both arms 1 s 132.1 -> 151.5 mm, 2 s 167.1 -> 173.4,
# left leg 4 s 159.3 -> 165.3) while lone markers gained (one marker 1 s 12.8 -> 8.6, 4 s
# 15.3 -> 13.7, scattered 37.2 -> 35.1)
MAX_GAPS = 1
METHOD = BLEND


@dataclass
class Blend:
    weights: np.ndarray  # (candidates,) summing to 1, 0 for those left out
    errors: np.ndarray  # (rounds,) the blend's RMS error in each test round (inf: not testable)
    own: float  # weighted mean of the members' own estimates (nan: none has one)
    score: float

    def members(self, names: Sequence[str]) -> dict[str, float]:
        return {names[c]: round(float(w), 3) for c, w in enumerate(self.weights) if w > 0}


def weights(score: np.ndarray, within: float = WITHIN) -> np.ndarray:
    """1 / score^2 for the methods within ``within`` x the best, 0 for the rest; sums to 1."""
    finite = np.isfinite(score)
    if not finite.any():
        return np.zeros_like(score)
    best = float(np.min(score[finite]))
    keep = finite & (score <= within * best) if np.isfinite(within) else finite
    w = np.where(keep, 1.0 / np.maximum(np.where(keep, score, 1.0), 1e-9) ** 2, 0.0)
    return w / w.sum()


def blend(
    score: np.ndarray,
    own: np.ndarray,
    test_values: Mapping[tuple[int, int], Mapping[Gap, np.ndarray]],
    tests: Sequence[Sequence[Gap] | None],
    truth: np.ndarray,
    within: float = WITHIN,
) -> Blend | None:
    """The best-scoring blend of a group's leading candidates (the best two, three, ... within
    ``within`` x the best score), or None when fewer than two can take part.

    ``test_values[c, s]`` are method ``c``'s fills of round ``s``'s test stretches ``tests[s]``.
    """
    finite = np.isfinite(score)
    if not finite.any():
        return None
    top = float(np.min(score[finite]))
    order = [int(c) for c in np.argsort(score, kind="stable") if finite[c] and score[c] <= within * top]
    chosen: Blend | None = None
    for n in range(2, len(order) + 1):
        lead = np.full(score.shape, np.inf)
        lead[order[:n]] = score[order[:n]]
        mix = _scored(weights(lead, np.inf), own, test_values, tests, truth)
        if mix is not None and (chosen is None or mix.score < chosen.score):
            chosen = mix
    return chosen


def _scored(
    w: np.ndarray,
    own: np.ndarray,
    test_values: Mapping[tuple[int, int], Mapping[Gap, np.ndarray]],
    tests: Sequence[Sequence[Gap] | None],
    truth: np.ndarray,
) -> Blend | None:
    """The blend with weights ``w``, scored on the test stretches and the members' own estimates."""
    members = np.flatnonzero(w > 0)
    if members.size < 2:
        return None
    errors = np.full(len(tests), np.inf)
    for s, ts in enumerate(tests):
        if not ts:
            continue
        sq, n = 0.0, 0
        for t in ts:
            got = [test_values.get((int(c), s), {}).get(t) for c in members]
            if any(v is None for v in got):
                sq = np.inf
                break
            mix = sum(w[c] * v for c, v in zip(members, got))
            sq += float(((mix - truth[t.start : t.stop, t.marker]) ** 2).sum())
            n += t.frames
        if np.isfinite(sq) and n:
            errors[s] = np.sqrt(sq / n)
    mine = own[members]
    known = np.isfinite(mine)
    own_mix = float(np.sum(w[members][known] * mine[known]) / np.sum(w[members][known])) if known.any() else np.nan
    table = [e for e in errors if np.isfinite(e)] + ([own_mix] if np.isfinite(own_mix) else [])
    if not table:
        return None
    return Blend(w, errors, own_mix, float(np.mean(table)))
