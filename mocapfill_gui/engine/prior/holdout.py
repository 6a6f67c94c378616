"""How wrong a prior fill probably is, measured: the same pattern hidden nearby, filled the same way.

The neighbours' spread (quality.py) says how uncertain the pose target is, which is what
decides a whole body part's error over seconds; but a short gap's error is set by the local
motion and the samples at its borders, which the spread knows nothing of, and it follows k
and the weights in ways no formula does. So, as auto and the classic methods do, the gaps'
own pattern (``grouping.place_tests``: the same markers, the same length) is hidden in
visible frames just before and just after each group, and the prior fills those test
stretches with the same settings in one extra run (the take's own frames resolved with the
tests hidden, so no test finds its truth among its neighbours; the database's indexes are
cached and shared). Each gap's figure is the RMS error of its marker's test fills.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.engine.api import Cancel, FillContext, FillOptions, FillOutcome, GapFill, LocalTest, Progress
from mocapfill_gui.engine.grouping import Group, group_gaps, place_tests
from mocapfill_gui.engine.prior import quality
from mocapfill_gui.engine.prior.neighbours import NoNeighbours
from mocapfill_gui.engine.prior.reuse import resolved

SIDES = (-1, 1)  # one test stretch just before each group, one just after

Runner = Callable[[FillContext, list[Gap], FillOptions, Progress, Cancel], list[FillOutcome]]


@dataclass(frozen=True)
class Holdout:
    """A gap's measured test error: RMS over ``frames`` frames of its own marker hidden nearby in
    ``tests`` stretches."""

    error: float
    frames: int
    tests: int
    fills: tuple[LocalTest, ...] = ()  # the test fills themselves, for the review's overlay


def place(ctx: FillContext, groups: list[Group], sides: tuple[int, ...] = SIDES) -> list[tuple[int, list[Gap]]]:
    """(group index, its test gaps) on every side in ``sides``; no two tests share a marker's samples."""
    visible = ~np.isnan(ctx.positions).any(axis=2)
    out: list[tuple[int, list[Gap]]] = []
    for side in sides:
        for i, tests in place_tests(groups, visible, side).items():
            out.append((i, tests))
            for t in tests:  # a later side keeps clear of these and of their visible borders
                visible[max(t.start - 1, 0) : t.stop + 1, t.marker] = False
    return out


def measure(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    run: Runner,
    progress: Progress,
    cancel: Cancel,
    sides: tuple[int, ...] = SIDES,
) -> dict[Gap, Holdout]:
    """Each gap's hold-out error (gaps whose pattern fits nowhere nearby are left out).

    Raises what ``run`` raises (``Cancelled``, ``PriorError``)."""
    groups = group_gaps(gaps)
    placed = place(ctx, groups, sides)
    flat = [t for _, ts in placed for t in ts]
    if not flat:
        return {}
    work = ctx.positions.copy()
    for t in flat:
        work[t.start : t.stop, t.marker] = np.nan
    test_ctx = replace(ctx, positions=work)
    opts = resolved(test_ctx, replace(options, values_only=True))
    outs = {o.gap: o for o in run(test_ctx, flat, opts, progress, cancel)}
    sums: dict[tuple[int, int], list[float]] = {}  # (group, marker) -> [squared error, frames, tests]
    kept: dict[tuple[int, int], list[LocalTest]] = {}
    for i, tests in placed:
        for t in tests:
            o = outs.get(t)
            if not isinstance(o, GapFill):
                continue
            d = o.values - ctx.positions[t.start : t.stop, t.marker]
            sq = float((d**2).sum())
            acc = sums.setdefault((i, t.marker), [0.0, 0.0, 0.0])
            acc[0] += sq
            acc[1] += t.frames
            acc[2] += 1
            where = f"hold-out {'before' if t.start < groups[i].start else 'after'} the gap"
            kept.setdefault((i, t.marker), []).append(
                LocalTest(t.start, t.stop, np.asarray(o.values, np.float32), float(np.sqrt(sq / t.frames)), where)
            )
    out: dict[Gap, Holdout] = {}
    for i, gr in enumerate(groups):
        for g in gr.gaps:
            a = sums.get((i, g.marker))
            if a is not None and a[1] > 0:
                err = float(np.sqrt(a[0] / a[1]))
                out[g] = Holdout(err, int(a[1]), int(a[2]), tuple(kept[i, g.marker]))
    return out


def lone_gaps(ctx: FillContext, gaps: list[Gap]) -> set[Gap]:
    """The gaps the hold-out measures: not body parts, whose spread estimate is calibrated (the
    hold-out changed no share there leave-one-actor-out and doubled their fill time: 2 s both
    arms against 1M frames, warm, 0.29 -> 1.11 s). A body part is judged on what vanished
    together in the take, not on the gaps asked for: one gap of a hidden arm refilled alone would
    otherwise be tested with the rest of the arm in view, an easier test than its real gap."""
    asked = set(gaps)
    whole = group_gaps(sorted(asked | set(find_gaps(ctx.positions).gaps), key=lambda g: (g.start, g.marker)))
    return {
        g for gr in whole if not quality.is_body_part(len(gr.gaps), gr.span, ctx.rate) for g in gr.gaps if g in asked
    }


def settle(
    ctx: FillContext,
    out: list[FillOutcome],
    lone: set[Gap],
    options: FillOptions,
    run: Runner,
    progress: Progress,
    cancel: Cancel,
) -> list[FillOutcome]:
    """``out`` with the lone gaps' estimates measured. The tests hide more of the take than the
    fill did; where that leaves no usable pose (a take with no complete frame, filled from its
    own partial frames), the fills keep the spread's estimate rather than fail."""
    filled = [o.gap for o in out if isinstance(o, GapFill) and o.gap in lone]
    try:
        measured = measure(ctx, filled, options, run, progress, cancel)
    except (NoNeighbours, MocapfillError):
        measured = {}
    return [quality.with_holdout(o, measured.get(o.gap)) if isinstance(o, GapFill) else o for o in out]
