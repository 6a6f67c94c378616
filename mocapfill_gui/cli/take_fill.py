"""Filling one take as ``mocapfill fill`` does it — the same steps for the batch's workers.

One function, so a batch's outputs equal what ``mocapfill fill`` writes for each take alone
(same options, same method choice, same samples): the options are built by the same parser code,
and the fill, the ``--max-quality`` decisions and the export happen here. So do the fixes that
``--fix`` asks for before the fill (``apply_fixes``): the check's findings of the chosen kinds at or
above the confidence asked, applied to the take, whose gaps (the cuts among them) are then filled.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mocapfill_gui.cli.report import Decision, decide_all
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import (
    Cancel,
    FillContext,
    FillOptions,
    Finding,
    FindingKind,
    GapFill,
    Progress,
    check_take,
    edits_of,
    fill_gaps,
    fix_order,
)
from mocapfill_gui.engine.ranges import groups_of

DEFAULT_FIX_CONFIDENCE = 0.5


@dataclass(frozen=True)
class FixRequest:
    """Which of the check's findings ``--fix`` applies before the fill."""

    kinds: tuple[FindingKind, ...] = ()
    min_confidence: float = DEFAULT_FIX_CONFIDENCE


@dataclass
class Fixed:
    take: Take  # with the fixes applied (``Take.edits``); the take itself when none was
    applied: list[Finding] = field(default_factory=list)  # in the order they apply
    skipped: list[Finding] = field(default_factory=list)  # found, but below the confidence asked


def apply_fixes(take: Take, request: FixRequest) -> Fixed:
    """The take with the findings ``request`` asks for fixed; nothing checked when it asks for none."""
    if not request.kinds:
        return Fixed(take)
    found = check_take(FillContext.from_take(take), request.kinds)
    applied = fix_order(f for f in found if f.confidence >= request.min_confidence)
    skipped = [f for f in found if f.confidence < request.min_confidence]
    return Fixed(take.edited(edits_of(applied)), applied, skipped)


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
