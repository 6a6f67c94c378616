"""Every fill leaves the engine with its error range (``GapFill.error_range``).

The table is the lab's own when one is configured (``FillOptions.calibration``, or the
``MOCAPFILL_CALIBRATION`` environment variable for every fill of a workstation), else the one
shipped with mocapfill. Ranges are stated after the fill: the values, the method's own
estimate and everything else about the fill stay as the method made them.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillContext, FillOutcome, GapFill, Partial
from mocapfill_gui.engine.ranges.features import Motion, groups_of
from mocapfill_gui.engine.ranges.model import Table, TableError, read_table, shipped_table
from mocapfill_gui.engine.ranges.predict import ranges

ENV = "MOCAPFILL_CALIBRATION"
_read: dict[tuple[str, float], Table] = {}


def table_for(path: str | Path | None) -> Table | None:
    """The table at ``path``, else at ``$MOCAPFILL_CALIBRATION``, else the shipped one (read once
    per file version). Raises ``model.TableError`` for a file that is not a table."""
    chosen = path or os.environ.get(ENV) or None
    if chosen is None:
        return shipped_table()
    p = Path(chosen)
    try:
        key = (str(p.resolve()), p.stat().st_mtime)
    except OSError as e:
        raise TableError(p, f"the calibration table cannot be read ({e.strerror or e})") from None
    if key not in _read:
        _read.clear()
        _read[key] = read_table(p)
    return _read[key]


def table_identity(path: str | Path | None) -> str:
    """Names the content of the table ``table_for(path)`` reads ("" without one): what decides
    which fills a --max-quality batch writes, so a changed table redoes its takes."""
    table = table_for(path)
    if table is None:
        return ""
    return hashlib.sha256(json.dumps(table.as_dict(), sort_keys=True).encode()).hexdigest()[:16]


class Stating:
    """States the ranges of one request's outcomes, the partial ones and the final ones; groups
    are those of the request's ``gaps``, so a group gets its range once it is all filled. An
    outcome handed over with its range comes back as that very object at the end when its range
    is the same, so a front end that compares what it was shown sees no change."""

    def __init__(self, ctx: FillContext, table: Table, gaps: Sequence[Gap]):
        self.ctx, self.table, self.gaps = ctx, table, list(gaps)
        self._made: tuple[Motion, dict] | None = None
        self._given: dict[int, tuple[GapFill, GapFill]] = {}  # id(outcome) -> (it, it with its range)

    def state(self, outcomes: Sequence[FillOutcome]) -> list[FillOutcome]:
        if not any(isinstance(o, GapFill) for o in outcomes):
            return list(outcomes)
        if self._made is None:
            self._made = (Motion(self.ctx.positions, self.ctx.rate), groups_of(self.gaps, self.ctx.subjects))
        motion, groups = self._made
        got = ranges(outcomes, self.ctx, self.table, groups, motion)
        out: list[FillOutcome] = []
        for o in outcomes:
            if not isinstance(o, GapFill) or o.gap not in got:
                out.append(o)
                continue
            before = self._given.get(id(o))
            if before is not None and before[0] is o and before[1].error_range == got[o.gap]:
                out.append(before[1])
                continue
            ranged = replace(o, error_range=got[o.gap])
            self._given[id(o)] = (o, ranged)
            out.append(ranged)
        return out

    def partial(self, partial: Partial | None) -> Partial | None:
        """``partial`` handed the outcomes with their ranges."""
        if partial is None:
            return None
        return lambda outcomes, settled: partial(self.state(outcomes), settled)
