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


def attach(
    outcomes: Sequence[FillOutcome], ctx: FillContext, table: Table | None, gaps: Sequence[Gap] | None = None
) -> list[FillOutcome]:
    """``outcomes`` with the range of each fill set; groups are those of ``gaps`` (the whole
    request; default the outcomes' own), so a group gets its range only once it is all filled."""
    if table is None or not any(isinstance(o, GapFill) for o in outcomes):
        return list(outcomes)
    groups = groups_of(gaps if gaps is not None else [o.gap for o in outcomes], ctx.subjects)
    got = ranges(outcomes, ctx, table, groups, Motion(ctx.positions, ctx.rate))
    return [replace(o, error_range=got[o.gap]) if isinstance(o, GapFill) and o.gap in got else o for o in outcomes]


def attaching(partial: Partial | None, ctx: FillContext, table: Table | None, gaps: Sequence[Gap]) -> Partial | None:
    """``partial`` handed the outcomes with their ranges (those of a group, once the group is in)."""
    if partial is None or table is None:
        return partial
    made: list[tuple[Motion, dict]] = []  # once, at the first hand-over

    def hand(outcomes: list[FillOutcome], settled: list[Gap]) -> None:
        if not made:
            made.append((Motion(ctx.positions, ctx.rate), groups_of(gaps, ctx.subjects)))
        motion, groups = made[0]
        got = ranges(outcomes, ctx, table, groups, motion)
        partial(
            [replace(o, error_range=got[o.gap]) if isinstance(o, GapFill) and o.gap in got else o for o in outcomes],
            settled,
        )

    return hand
