"""The error ranges a technician decides by: a gap's, a group's, and a bulk accept that keeps groups whole.

A fill's range (``GapFill.error_range``: a centre and an 80 % interval) is what the table shows
and the traffic light reads (its upper end). A group that vanished together is judged as one
unit by its own range: "Accept all better than" takes a group whole when the upper end of the
group's range is below the limit and leaves it whole otherwise; only when asked (``split``)
does it judge each marker by its own range. A review saved before ranges has only the
methods' estimates: those stand in, and the words say so (Qt-free, so the GUI and tests agree).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.ranges import ErrorRange
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, UNFILLED, Decide, ReviewSession

LISTED = 6  # units named one by one before "and N more"


def marker_range(session: ReviewSession, gap: Gap) -> ErrorRange | None:
    c = session.entries[gap].candidate
    return c.error_range.marker if c is not None and c.error_range is not None else None


def group_range(session: ReviewSession, gaps: Sequence[Gap]) -> ErrorRange | None:
    """The range of ``gaps`` as one unit: their own group range when one fill stated it for all
    of them; else, where each has a range, the frame-weighted RMS of their centres and ends (an
    RMS error is that of its parts, so it lies between the RMS of their lower and of their upper
    ends); None while a member has no range."""
    if len(gaps) == 1:
        return marker_range(session, gaps[0])
    ranges = []
    for g in gaps:
        c = session.entries[g].candidate
        if c is None or c.error_range is None:
            return None
        ranges.append(c.error_range)
    whole = {r.group for r in ranges}
    if len(whole) == 1 and None not in whole and ranges[0].group_size == len(gaps):
        return ranges[0].group
    w = np.array([g.frames for g in gaps], float)

    def rms(values) -> float:
        return float(np.sqrt(np.sum(np.square(values) * w) / np.sum(w)))

    marks = [r.marker for r in ranges]
    return ErrorRange(
        rms([m.centre for m in marks]),
        rms([m.low for m in marks]),
        rms([m.high for m in marks]),
        f"combined from its {len(gaps)} markers' ranges (they were not filled together)",
        min(m.tests for m in marks),
        min(m.similar for m in marks),
    )


def unit_range(session: ReviewSession, gaps: Sequence[Gap]) -> ErrorRange | None:
    """What a row of the table stands for: one gap's range, or its group's."""
    return marker_range(session, gaps[0]) if len(gaps) == 1 else group_range(session, gaps)


def upper(session: ReviewSession, gaps: Sequence[Gap]) -> float | None:
    """The figure decisions hold against a limit (take's units): the upper end of the range, or
    where a fill has none (a review saved before ranges) its estimate."""
    r = unit_range(session, gaps)
    if r is not None:
        return r.high
    if len(gaps) == 1:
        c = session.entries[gaps[0]].candidate
        return c.quality if c is not None else None
    return session.group_quality(gaps)


@dataclass
class BulkAccept:
    """What "Accept all better than" takes and what it leaves, unit by unit."""

    taken: list[tuple[Gap, ...]] = field(default_factory=list)  # units accepted (their waiting members)
    left: list[tuple[tuple[Gap, ...], float | None, str]] = field(default_factory=list)  # (unit, upper, why)

    @property
    def gaps(self) -> list[Gap]:
        return [g for unit in self.taken for g in unit]


def plan_accept_better(session: ReviewSession, max_error: float, split: bool = False) -> BulkAccept:
    """Which waiting candidates a limit of ``max_error`` (take's units) accepts: each group as
    one unit by the upper end of its range (``split``: each marker by its own)."""
    plan = BulkAccept()
    units = [(g,) for g in session.gaps] if split else session.groups
    for unit in units:
        waiting = tuple(g for g in unit if session.entries[g].state == CANDIDATE)
        if not waiting:
            continue
        if any(session.entries[g].state == UNFILLED for g in unit):
            plan.left.append((unit, None, "not every marker of the group has a fill yet"))
            continue
        top = upper(session, unit)
        if top is None:
            plan.left.append((unit, None, "no error range or estimate"))
        elif top < max_error:
            plan.taken.append(waiting)
        else:
            plan.left.append((unit, top, ""))
    return plan


def accept_better_than(session: ReviewSession, max_error: float, text_limit: str = "", split: bool = False) -> Decide:
    """The command "Accept all better than" pushes (``plan_accept_better``)."""
    plan = plan_accept_better(session, max_error, split)
    n = len(plan.gaps)
    return Decide(session, plan.gaps, ACCEPTED, text=f"Accept {n} fills better than {text_limit or f'{max_error:g}'}")


def _plural(n: int, word: str, many: str | None = None) -> str:
    return f"{n} {word if n == 1 else many or word + 's'}"


def _unit_name(session: ReviewSession, unit: Sequence[Gap]) -> str:
    g = unit[0]
    if len(unit) == 1:
        return f"{session.label(g)} {session.frames_text(g)}"
    return f"{session.label(g)} and {len(unit) - 1} more ({len(unit)} markers) {session.frames_text(g)}"


def _units_text(session: ReviewSession, units, to_mm: float) -> str:
    def one(unit, top) -> str:
        return _unit_name(session, unit) + (f" (up to {top * to_mm:.1f} mm)" if top is not None else "")

    shown = ", ".join(one(u, t) for u, t in units[:LISTED])
    return shown + (f" and {len(units) - LISTED} more" if len(units) > LISTED else "")


def accept_better_summary(
    session: ReviewSession, plan: BulkAccept, limit_text: str, to_mm: float = 1.0, done: bool = True, split=False
) -> str:
    """After "Accept all better than": how many it took and which it left, unit by unit."""
    how = "each marker by its own range" if split else "a group as one unit, by its range"
    taken = plan.taken if done else []
    if taken:
        groups = sum(1 for u in taken if len(u) > 1)
        what = _plural(len(plan.gaps), "fill") + (f" ({_plural(groups, 'group')} whole)" if groups else "")
        tops = [(u, upper(session, u)) for u in taken]
        lines = [
            f"Accepted {what} whose error is below {limit_text} at the upper end of its 80 % range ({how}):",
            _units_text(session, sorted(tops, key=lambda x: x[1] or 0.0), to_mm) + ".",
        ]
    else:
        lines = [f"No waiting fill's error is below {limit_text} at the upper end of its range; nothing was accepted."]
    worse = sorted(((u, t) for u, t, why in plan.left if not why), key=lambda x: -(x[1] or 0.0))
    other = [(u, why) for u, _, why in plan.left if why]
    rest = []
    if worse:
        n = sum(len(u) for u, _ in worse)
        rest.append(
            f"{_plural(n, 'candidate')} that may err {limit_text} or more ({_units_text(session, worse, to_mm)})"
        )
    for why in dict.fromkeys(w for _, w in other):
        units = [u for u, w in other if w == why]
        rest.append(f"{_plural(sum(len(u) for u in units), 'candidate')} with {why} "
                    f"({_units_text(session, [(u, None) for u in units], to_mm)})")  # fmt: skip
    if rest:
        lines.append("Left waiting for your decision: " + "; ".join(rest) + ".")
    if not split and any(len(u) > 1 for u, _ in worse):
        lines.append("Shift+click the button to judge each marker of a group by its own range.")
    unfilled = session.gaps_in(UNFILLED)
    if unfilled:
        lines.append(f"{_plural(len(unfilled), 'gap has', 'gaps have')} no fill yet.")
    return "\n\n".join(lines)
