"""The prior resolved once for several runs on variants of one take.

Auto fills hidden copies of the take many times (each test round, in batches of groups).
Resolving the prior afresh for each run would rebuild the take's own-frames chunk, its
neighbour index and the rigidity table every time; resolved once per variant, later runs
of that variant find all three cached. The own frames come from the variant itself (its
test stretches hidden), so no run can find the truth it is tested on among its neighbours.
"""

from __future__ import annotations

from dataclasses import replace

from mocapfill_gui.engine.api import FillContext, FillOptions
from mocapfill_gui.engine.prior.resolve import resolve_prior


def resolved(ctx: FillContext, options: FillOptions, progress=None, cancel=None) -> FillOptions:
    """``options`` with the prior for ``ctx`` resolved: the database (plus ``ctx``'s own
    complete frames when ``self_prior`` is on) in place of paths, ``self_prior`` off.

    Raises ``PriorError`` as ``run_prior`` would."""
    db = resolve_prior(options.prior, ctx, options, progress, cancel)
    return replace(options, prior=db, self_prior=False)
