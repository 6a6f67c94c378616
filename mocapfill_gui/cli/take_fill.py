"""Filling one take as ``mocapfill fill`` does it — the same steps for the batch's workers.

One function, so a batch's outputs equal what ``mocapfill fill`` writes for each take alone
(same options, same method choice, same samples): the options are built by the same parser code,
and the fill, the ``--max-quality`` decisions and the export happen here.
"""

from __future__ import annotations

from dataclasses import dataclass

from mocapfill_gui.cli.report import Decision, decide_all
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import Cancel, FillContext, FillOptions, GapFill, Progress, fill_gaps
from mocapfill_gui.engine.ranges import groups_of


@dataclass
class TakeFill:
    ctx: FillContext
    decisions: list[Decision]

    @property
    def fills(self) -> dict:
        """The fills that go into the output (``--max-quality`` may have left some out)."""
        return {d.outcome.gap: d.outcome.values for d in self.decisions if d.written and isinstance(d.outcome, GapFill)}


def fill_take(
    take: Take,
    gaps: list[Gap],
    options: FillOptions,
    max_quality_mm: float | None,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> TakeFill:
    ctx = FillContext.from_take(take)
    outcomes = fill_gaps(ctx, gaps, options, progress=progress, cancel=cancel)
    return TakeFill(ctx, decide_all(outcomes, ctx.units, max_quality_mm, groups_of(gaps, ctx.subjects)))
