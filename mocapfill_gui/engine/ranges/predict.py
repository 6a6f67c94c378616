"""Stating the range of every fill: its marker's, and its group's as one unit."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillContext, FillOutcome, GapFill
from mocapfill_gui.engine.ranges.error_range import ErrorRange, FillRange
from mocapfill_gui.engine.ranges.features import FillFacts, Motion, describe, groups_of
from mocapfill_gui.engine.ranges.model import Model, Table
from mocapfill_gui.engine.ranges.subjects import Subject, group, lone, member

TEST_WORDS = {
    "auto": "test round(s)",
    "prior": "hold-out test(s)",
    "rigid": "hold-out test(s)",
    "pattern": "hold-out test(s)",
    "spline": "hold-out test(s)",
    "linear": "hold-out test(s)",
}


def _basis(s: Subject, n_similar: int, own: str) -> str:
    """ "4 hold-out tests near the gap, 37 similar gaps in the calibration" style."""
    what = "group" if s.level == "group" else "gap"
    n = len(s.tests)
    if n:
        tests = f"{n} {TEST_WORDS.get(s.method, 'test(s)').replace('(s)', 's' if n != 1 else '')} near the {what}"
    else:
        tests = f"no test near the {what}; {own}"
    similar = "similar groups" if s.level == "group" else "similar gaps"
    if s.level == "member":
        similar = "markers in similar groups"
    return f"{tests}, {n_similar} {similar} in the calibration"


def state(model: Model, s: Subject, own: str, group_log: float | None = None) -> tuple[ErrorRange, float]:
    """The range of ``s`` and the log of its centre (a member's range is stated from its group's)."""
    c = model.centre_log(s, group_log)
    cell = model.cell(s.seconds)
    k = cell.scale(s)
    r = ErrorRange(
        math.exp(c + k * cell.mid),
        math.exp(c + k * cell.low),
        math.exp(c + k * cell.high),
        _basis(s, cell.n, own),
        len(s.tests),
        cell.n,
    )
    return r, c + k * cell.mid


def _own_words(fills: Sequence[GapFill]) -> str:
    """What the method's own estimate rests on, shortly, for a fill without local tests."""
    m = fills[0].ref.chosen
    return {"prior": "the neighbours' spread", "rigid": "the donors' scatter"}.get(m, "the method's own estimate")


def ranges(
    outcomes: Sequence[FillOutcome],
    ctx: FillContext,
    table: Table | None,
    groups: Mapping[Gap, tuple[Gap, ...]] | None = None,
    motion: Motion | None = None,
) -> dict[Gap, FillRange]:
    """The range of every fill of ``outcomes`` (filled in ``ctx``) that ``table`` has a model
    for; ``groups`` as in ``features.describe``. A group gets a range only when every member
    was filled here (a group figure of part of a group would not be the group's)."""
    if table is None:
        return {}
    if groups is None:
        groups = groups_of([o.gap for o in outcomes], ctx.subjects)
    facts = describe(outcomes, ctx, groups, motion)
    fills = {o.gap: o for o in outcomes if isinstance(o, GapFill)}
    by_group: dict[tuple[Gap, ...], list[Gap]] = {}
    for g in facts:
        by_group.setdefault(groups.get(g, (g,)), []).append(g)
    out: dict[Gap, FillRange] = {}
    for members, filled in by_group.items():
        mine = [facts[g] for g in filled]
        own = _own_words([fills[g] for g in filled])
        if len(members) == 1 or mine[0].group_size == 1:
            for g, f in zip(filled, mine):
                r = _lone(table, f, own)
                if r is not None:
                    out[g] = FillRange(r)
            continue
        if len(filled) != len(members):
            continue
        out.update(_grouped(table, filled, mine, own))
    return out


def _lone(table: Table, f: FillFacts, own: str) -> ErrorRange | None:
    s = lone(f)
    model = table.model(f.method, "gap")
    if s is None or model is None:
        return None
    return state(model, s, own)[0]


def _grouped(table: Table, gaps: list[Gap], facts: list[FillFacts], own: str) -> dict[Gap, FillRange]:
    g_model = table.model(facts[0].method, "group")
    m_model = table.model(facts[0].method, "member")
    g = group(facts, [x.frames for x in gaps])
    if g is None or g_model is None:
        return {}
    g_range, g_log = state(g_model, g, own)
    out: dict[Gap, FillRange] = {}
    for gap, f in zip(gaps, facts):
        m = member(f, g)
        if m is None or m_model is None:
            continue
        out[gap] = FillRange(state(m_model, m, own, g_log)[0], g_range, len(gaps))
    return out
