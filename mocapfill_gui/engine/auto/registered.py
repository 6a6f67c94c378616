"""``auto`` as the method registry runs it: choosing among the registry's own methods.

The registry names ``auto``'s ``run`` by module and name and knows nothing else of it; here
its other methods become ``auto``'s candidates. The prior is the costly one (tested only where
it can win) and is resolved once per test round (``prior.reuse``); the methods that follow the
body may fill a gap seen on one side only.
"""

from __future__ import annotations

from functools import cache

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import registry
from mocapfill_gui.engine.api import Cancel, FillContext, FillOptions, FillOutcome, Partial, Progress
from mocapfill_gui.engine.auto.choice import Candidate, run_auto
from mocapfill_gui.engine.prior.reuse import resolved as resolved_prior


@cache
def candidates() -> dict[str, Candidate]:
    """The registry's methods (but ``auto``) as candidates, by name."""
    return {
        m.name: Candidate(
            m.run,
            costly=m.family == registry.Family.PRIOR,
            share=resolved_prior if m.uses_prior else None,
            extrapolates=m.name in registry.EXTRAPOLATING,
        )
        for m in registry.BASE
    }


def run_registered(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress,
    cancel: Cancel,
    partial: Partial | None = None,
) -> list[FillOutcome]:
    return run_auto(ctx, gaps, options, progress, cancel, partial, candidates=candidates())
