"""How honest a table's ranges are on examples whose true error is known.

Per method and kind of case: the share of true errors inside the stated interval, the median
ratio of its ends, and the share of true errors within 0.5-2x the stated centre. ``judge``
states each example's range as a fill would (a member from its group's centre).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.ranges.error_range import ErrorRange
from mocapfill_gui.engine.ranges.learn import Example
from mocapfill_gui.engine.ranges.model import Table
from mocapfill_gui.engine.ranges.predict import state


@dataclass(frozen=True)
class Judged:
    example: Example
    range: ErrorRange

    @property
    def inside(self) -> bool:
        return self.range.low <= self.example.true <= self.range.high

    @property
    def ratio(self) -> float:
        return self.range.high / max(self.range.low, 1e-12)

    @property
    def centred(self) -> bool:
        return 0.5 <= self.example.true / max(self.range.centre, 1e-12) <= 2.0


def judge_table(table: Table, exs: Sequence[Example]) -> list[Judged]:
    """Each example with the range ``table`` states for it (those it has no model for left out)."""
    groups: dict[tuple, float] = {}
    out: list[Judged] = []
    for level in ("gap", "group", "member"):
        for e in exs:
            s = e.subject
            if s.level != level:
                continue
            model = table.model(s.method, level)
            if model is None or (level == "member" and e.key not in groups):
                continue
            r, c = state(model, s, "", groups.get(e.key))
            if level == "group":
                groups[e.key] = c
            out.append(Judged(e, r))
    return out


@dataclass(frozen=True)
class Summary:
    n: int
    inside: float  # share of true errors inside the interval
    ratio: float  # median high / low
    centred: float  # share within 0.5-2x of the centre
    low_miss: float  # share below the interval (too cautious)
    high_miss: float  # share above it (too optimistic)


def summarise(judged: Sequence[Judged], where: Callable[[Judged], bool] = lambda j: True) -> Summary | None:
    mine = [j for j in judged if where(j)]
    if not mine:
        return None
    return Summary(
        len(mine),
        float(np.mean([j.inside for j in mine])),
        float(np.median([j.ratio for j in mine])),
        float(np.mean([j.centred for j in mine])),
        float(np.mean([j.example.true < j.range.low for j in mine])),
        float(np.mean([j.example.true > j.range.high for j in mine])),
    )
