"""Auto's choice per member, where no one method fills a whole group.

A group is chosen as one (``choice``) when some method fills every gap of it and passes every
test round another method passed. Where none does (markers vanishing together at the take's
start or end, where only the methods that follow the body can fill some members; a long chain
of occlusions in which each method misses a member or a test stretch), a choice for the whole
group would leave every member unfilled although most were filled, and measured, by some method.
So each member is decided on its own, with the evidence auto already has for its marker: the
marker's own test stretches in each round and each method's own estimate for its gap.

The members that chose the same method form the sub-group that method fills. Among the methods
that filled a member's real gap, the one that failed fewest of the marker's test rounds (a
round counts where one of them passed) wins, then the lowest mean of its passed rounds and its
own estimate, as the group's score is made (``scores.combined``). A member no method filled is
left unfilled with every method's reason.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOutcome, GapFill, Unfillable
from mocapfill_gui.engine.auto.scores import own_estimate
from mocapfill_gui.engine.fill_meta import Skip, SkipReason

NOT_RUN = "not run on this gap"
PART_WORDS = "not tested: it cannot fill every gap of the group"


@dataclass(frozen=True)
class MemberScores:
    """One member's figures per candidate method (rows in the candidates' order)."""

    tests: np.ndarray  # (methods, rounds) RMS error on the marker's test stretch (inf: failed or none)
    own: np.ndarray  # (methods,) the method's own estimate for the gap (inf: it could not fill it)
    score: np.ndarray  # (methods,) mean of its passed rounds and its own estimate (inf: no fill)
    failed: np.ndarray  # (methods,) counted rounds it was tested in and failed
    counted: int  # rounds in which some method that filled the gap passed
    frames: np.ndarray  # (rounds,) the marker's test length per round (0: none placed)
    chosen: int | None  # the winning method, None when no method filled the gap


def member_scores(
    gap: Gap,
    group: int,
    real: Sequence[Mapping[Gap, FillOutcome]],
    by_marker: Mapping[tuple[int, int, int], Mapping[int, float]],
    placed: Sequence[Mapping[int, list[Gap]]],
) -> MemberScores:
    """The member ``gap`` of group ``group``, scored on its marker's own evidence."""
    n_c, n_r = len(real), len(placed)
    tests = np.full((n_c, n_r), np.inf)
    tested = np.zeros((n_c, n_r), dtype=bool)
    for c in range(n_c):
        for s in range(n_r):
            per = by_marker.get((group, c, s))
            if per is not None and gap.marker in per:
                tested[c, s] = True
                tests[c, s] = per[gap.marker]
    fills = np.array([isinstance(r.get(gap), GapFill) for r in real], dtype=bool)
    own = np.array([own_estimate(r, [gap]) if f else np.inf for r, f in zip(real, fills)])
    rounds = (np.isfinite(tests) & fills[:, None]).any(axis=0)
    failed = (tested & ~np.isfinite(tests) & rounds[None, :]).sum(axis=1)
    score = np.full(n_c, np.inf)
    for j in np.flatnonzero(fills):
        vals = [v for v in tests[j, rounds] if np.isfinite(v)] + ([own[j]] if np.isfinite(own[j]) else [])
        score[j] = float(np.mean(vals)) if vals else np.nan
    frames = np.zeros(n_r, dtype=int)
    for s, p in enumerate(placed):
        frames[s] = max((t.frames for t in p.get(group, ()) if t.marker == gap.marker), default=0)
    chosen = None
    if fills.any():
        # fewest failed rounds, then the lowest score (a method with no figure at all last), then the order tried
        key = [(int(failed[c]), np.isnan(score[c]), 0.0 if np.isnan(score[c]) else score[c], c) for c in range(n_c)]
        chosen = min((k for k in key if fills[k[3]]), key=lambda k: k[:3])[3]
    return MemberScores(tests, own, score, failed, int(rounds.sum()), frames, chosen)


def unfilled_reason(gap: Gap, names: Sequence[str], real: Sequence[Mapping[Gap, FillOutcome]]) -> str:
    """Why no method filled ``gap``: every candidate's own reason (never empty)."""
    parts = []
    for m, r in zip(names, real):
        o = r.get(gap)
        parts.append(f"{m}: {o.reason if isinstance(o, Unfillable) else NOT_RUN}")
    return f"no method could fill this gap ({'; '.join(parts)})"


def basis_words(ms: MemberScores, n_group: int, names: Sequence[str]) -> str:
    """How the member's method was chosen, in words, before auto's usual basis."""
    assert ms.chosen is not None
    words = f"no one method could fill all {n_group} gaps that vanish together here, so this gap was decided on its own"
    failed = int(ms.failed[ms.chosen])
    if failed:
        words += f"; {names[ms.chosen]} failed {failed} of its marker's {ms.counted} test round(s), the fewest"
    return words + ". "


def for_member(skip: Skip, gap: Gap, real: Mapping[Gap, FillOutcome]) -> Skip:
    """``skip`` as it reads for one member: a method left untested for not filling the whole
    group may still have filled this gap, and then "cannot fill the real gap" would be untrue."""
    if skip.reason is SkipReason.CANNOT_FILL and isinstance(real.get(gap), GapFill):
        return Skip(skip.method, skip.reason, PART_WORDS)
    return skip
