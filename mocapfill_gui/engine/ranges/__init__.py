"""Error ranges of fills: what the front ends use of them (a face imported on first use).

A range is a central estimate of a fill's RMS error and an 80 % interval, for a lone gap, a
group as one unit and each marker in a group, stated from a calibration table
(docs/methods.md#error-ranges). The package is imported by ``engine.api`` (``GapFill``
holds a ``FillRange``), so this face imports nothing until a member is used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.engine.ranges.attach import table_for, table_identity
    from mocapfill_gui.engine.ranges.cases import ArchiveTake, archive_cases
    from mocapfill_gui.engine.ranges.collect import RecordFile, records_of
    from mocapfill_gui.engine.ranges.error_range import COVERAGE, ErrorRange, FillRange
    from mocapfill_gui.engine.ranges.features import METHODS, groups_of
    from mocapfill_gui.engine.ranges.judge import judge_table, summarise
    from mocapfill_gui.engine.ranges.learn import examples, learn_table
    from mocapfill_gui.engine.ranges.model import Table, TableError

EXPORTS = {
    "table_for": "mocapfill_gui.engine.ranges.attach",
    "table_identity": "mocapfill_gui.engine.ranges.attach",
    "ArchiveTake": "mocapfill_gui.engine.ranges.cases",
    "archive_cases": "mocapfill_gui.engine.ranges.cases",
    "RecordFile": "mocapfill_gui.engine.ranges.collect",
    "records_of": "mocapfill_gui.engine.ranges.collect",
    "COVERAGE": "mocapfill_gui.engine.ranges.error_range",
    "ErrorRange": "mocapfill_gui.engine.ranges.error_range",
    "FillRange": "mocapfill_gui.engine.ranges.error_range",
    "METHODS": "mocapfill_gui.engine.ranges.features",
    "groups_of": "mocapfill_gui.engine.ranges.features",
    "judge_table": "mocapfill_gui.engine.ranges.judge",
    "summarise": "mocapfill_gui.engine.ranges.judge",
    "examples": "mocapfill_gui.engine.ranges.learn",
    "learn_table": "mocapfill_gui.engine.ranges.learn",
    "Table": "mocapfill_gui.engine.ranges.model",
    "TableError": "mocapfill_gui.engine.ranges.model",
}
__all__ = sorted(EXPORTS)
__getattr__, __dir__ = exports(__name__, EXPORTS)
