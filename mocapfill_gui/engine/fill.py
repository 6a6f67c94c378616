"""One entry point for every fill method, used alike by the CLI, the GUI worker and benchmarks.

Methods live in their own modules and are imported on first use, so a CLI call that only
needs a linear fill never pays for the prior database code.
"""
from __future__ import annotations

import importlib
from typing import Callable

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.fill_types import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    Progress,
    Unfillable,
)

MethodRunner = Callable[[FillContext, list[Gap], FillOptions, Progress, Cancel], list[FillOutcome]]

METHODS: dict[str, str] = {
    "linear": "mocapfill_gui.engine.classic_fills:run_linear",
    "spline": "mocapfill_gui.engine.classic_fills:run_spline",
    "pattern": "mocapfill_gui.engine.classic_fills:run_pattern",
    "rigid": "mocapfill_gui.engine.classic_fills:run_rigid",
    "prior": "mocapfill_gui.engine.prior_fill:run_prior",
    "auto": "mocapfill_gui.engine.auto_choice:run_auto",
}

DONOR_METHODS = ("pattern", "rigid")
SEEN_RATIO = 20  # a marker seen for fewer than 1/20 of a gap's length has no placement to carry through it


def method_runner(method: str) -> MethodRunner:
    try:
        target = METHODS[method]
    except KeyError:
        raise ValueError(f"unknown fill method {method!r}; choose one of {', '.join(METHODS)}") from None
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)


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
) -> list[FillOutcome]:
    """Fill ``gaps`` with ``options.method``; one outcome per gap, in the order given.

    Gaps longer than ``options.max_gap_s`` are refused up front. Raises ``Cancelled`` when
    ``cancel()`` turns true; nothing partial is returned then.
    """
    progress = progress or _no_progress
    cancel = cancel or _never
    runner = method_runner(options.method)
    refused: dict[Gap, Unfillable] = {}
    todo = []
    seen = (~np.isnan(ctx.positions).any(axis=2)).sum(axis=0) if gaps else None
    for g in gaps:
        if options.max_gap_s is not None and g.frames / ctx.rate > options.max_gap_s + 1e-9:
            refused[g] = Unfillable(
                g, options.method, f"gap of {g.frames / ctx.rate:.2f} s is longer than --max-gap {options.max_gap_s:g} s"
            )
        elif g.frames > SEEN_RATIO * seen[g.marker]:
            refused[g] = Unfillable(
                g,
                options.method,
                f"{ctx.labels[g.marker]} is seen in only {seen[g.marker]} frames of the take, too few to place it "
                f"through a {g.frames}-frame gap",
            )
        else:
            todo.append(g)
    if cancel():
        raise Cancelled()
    done = {o.gap: o for o in runner(ctx, todo, options, progress, cancel)} if todo else {}
    progress(1.0, "done")
    return [refused.get(g) or done[g] for g in gaps]


__all__ = ["fill_gaps", "method_runner", "METHODS", "DONOR_METHODS", "Cancelled"]
