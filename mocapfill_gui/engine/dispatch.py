"""One entry point for every fill method, used alike by the CLI, the GUI worker and benchmarks."""

from __future__ import annotations

import logging
import time

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    Partial,
    Progress,
    Unfillable,
)
from mocapfill_gui.engine.ranges.attach import Stating, table_for
from mocapfill_gui.engine.registry import load_all, method
from mocapfill_gui.engine.subjects import fill_per_subject
from mocapfill_gui.engine.threads import single_blas_thread

log = logging.getLogger(__name__)
SEEN_RATIO = 20  # a marker seen for fewer than 1/20 of a gap's length has no placement to carry through it


def _no_progress(fraction: float, message: str) -> None:
    pass


def _never() -> bool:
    return False


def fill_gaps(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
    partial: Partial | None = None,
) -> list[FillOutcome]:
    """Fill ``gaps`` with ``options.method``; one outcome per gap, in the order given.

    Gaps longer than ``options.max_gap_s`` seconds or ``max_gap_frames`` frames are refused up
    front. A take of several actors is filled one subject at a time (engine/subjects.py).
    ``partial(outcomes, settled)``, if given, receives candidates as soon as the method has them
    (see ``api.Partial``). Raises
    ``Cancelled`` when ``cancel()`` turns true; the caller decides what becomes of partial
    results it was handed (the GUI takes them back).
    """
    progress = progress or _no_progress
    stop = cancel or _never
    outcomes = fill_per_subject(
        ctx, gaps, options, progress, lambda c, g, o, p, part: _fill(c, g, o, p, stop, part), partial
    )
    progress(1.0, "done")
    return outcomes


def _fill(
    ctx: FillContext, gaps: list[Gap], options: FillOptions, progress: Progress, cancel: Cancel, partial: Partial | None
) -> list[FillOutcome]:
    info = method(options.method)
    refused: dict[Gap, Unfillable] = {}
    todo = []
    seen = (~np.isnan(ctx.positions).any(axis=2)).sum(axis=0)
    for g in gaps:
        if options.max_gap_s is not None and g.frames / ctx.rate > options.max_gap_s + 1e-9:
            refused[g] = Unfillable(
                g, info.name, f"gap of {g.frames / ctx.rate:.2f} s is longer than --max-gap {options.max_gap_s:g} s"
            )
        elif options.max_gap_frames is not None and g.frames > options.max_gap_frames:
            refused[g] = Unfillable(
                g, info.name, f"gap of {g.frames} frames is longer than --max-gap {options.max_gap_frames}f"
            )
        elif g.frames > SEEN_RATIO * seen[g.marker]:
            refused[g] = Unfillable(
                g,
                info.name,
                f"{ctx.name_of(g.marker)} is seen in only {seen[g.marker]} frames of the take, too few to place it "
                f"through a {g.frames}-frame gap",
            )
        else:
            todo.append(g)
    if cancel():
        raise Cancelled()
    if partial is not None and refused:
        partial(list(refused.values()), list(refused))
    table = None if options.values_only else table_for(options.calibration)
    stating = Stating(ctx, table, gaps) if table is not None else None
    if stating is not None:
        partial = stating.partial(partial)
    t0 = time.perf_counter()
    load_all()  # before the BLAS limit, which holds only for libraries loaded by then
    try:
        with single_blas_thread():
            run = info.run(ctx, todo, options, progress, cancel, partial) if todo else []
            done = {o.gap: o for o in (stating.state(run) if stating is not None else run)}
    except Cancelled:
        log.info(
            "%s fill of %d gaps in %s cancelled after %.2f s", info.name, len(todo), ctx.name, time.perf_counter() - t0
        )
        raise
    filled = sum(1 for o in done.values() if not isinstance(o, Unfillable))
    log.info(
        "%s filled %d of %d gaps in %s (%d refused up front) in %.2f s",
        info.name,
        filled,
        len(todo),
        ctx.name or "the take",
        len(refused),
        time.perf_counter() - t0,
    )
    return [refused.get(g) or done[g] for g in gaps]


__all__ = ["Cancelled", "fill_gaps"]
