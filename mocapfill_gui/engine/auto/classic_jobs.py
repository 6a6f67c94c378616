"""Auto's classic share as self-contained jobs: one method on one batch of groups, its real
fills and then its test rounds, with nothing but the take, the options and the job.

Why jobs: they are independent of each other (a test round hides its stretches in a private
copy of the take and puts them back; a method's test donors come only from its own real fills),
so the same job gives the same outcomes in this process or in the helper process
(``helper_process``), in any order, and auto can run the classic methods on the second core
while this one runs the prior.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    GapFill,
    MethodRunner,
    Progress,
    Unfillable,
    scaled,
)
from mocapfill_gui.engine.fill_meta import FAILED_WORDS

log = logging.getLogger(__name__)
ONE_SIDED_WHY = (
    "auto extrapolates only with methods that follow the body (prior, rigid), never with {method}'s "
    "flat continuation; choose {method} yourself to have it anyway"
)


class Hider:
    """One private copy of the take: a test run hides its samples in it, then puts them back."""

    def __init__(self, ctx: FillContext):
        self.ctx = ctx
        self.work = ctx.positions.copy()

    @contextmanager
    def hidden(self, tests: list[Gap]) -> Iterator[FillContext]:
        for t in tests:
            self.work[t.start : t.stop, t.marker] = np.nan
        try:
            yield replace(self.ctx, positions=self.work)
        finally:
            for t in tests:
                self.work[t.start : t.stop, t.marker] = self.ctx.positions[t.start : t.stop, t.marker]


def run_method(
    run: MethodRunner,
    method: str,
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    say: Progress,
    cancel: Cancel,
) -> dict[Gap, FillOutcome]:
    """``method`` on ``gaps``; a method that cannot serve the take (or fails) leaves them unfilled."""
    if not gaps:
        return {}
    try:
        outcomes = run(ctx, gaps, replace(options, method=method), say, cancel)
    except Cancelled:
        raise
    except MocapfillError as e:  # e.g. a prior that cannot serve this take: out of the running
        log.info("auto: %s cannot take part: %s", method, e)
        return {g: Unfillable(g, method, f"{method} {FAILED_WORDS}: {e}") for g in gaps}
    except Exception as e:  # a bug in one method must not cost the others; logged with its traceback
        log.exception("auto: %s failed", method)
        return {g: Unfillable(g, method, f"{method} {FAILED_WORDS}: {type(e).__name__}: {e}") for g in gaps}
    return {o.gap: o for o in outcomes}


def real_fills(
    run: MethodRunner,
    method: str,
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    one_sided: Mapping[Gap, str],
    extrapolates: bool,
    say: Progress,
    cancel: Cancel,
) -> dict[Gap, FillOutcome]:
    """``method`` on the real gaps; those seen on one side only (``one_sided``: where they are) only
    if it can extrapolate. Neighbour poses are left for the fills auto keeps: most lose."""
    options = replace(options, pose_later=options.neighbour_poses)
    if extrapolates:
        return run_method(run, method, ctx, gaps, options, say, cancel)
    out: dict[Gap, FillOutcome] = {
        g: Unfillable(g, method, f"{one_sided[g]}: {ONE_SIDED_WHY.format(method=method)}")
        for g in gaps
        if g in one_sided
    }
    out.update(run_method(run, method, ctx, [g for g in gaps if g not in out], options, say, cancel))
    return out


@dataclass(frozen=True)
class CheapJob:
    """Method ``method`` (auto's candidate ``c``) on batch ``batch``: its real gaps, and per
    test round the test stretches of each of its groups."""

    batch: int
    c: int
    method: str
    gaps: tuple[Gap, ...]
    tests: tuple[tuple[tuple[int, tuple[Gap, ...]], ...], ...]  # per round: (group, its test stretches)
    one_sided: tuple[tuple[Gap, str], ...]  # gaps seen on one side only, and where they are
    hinted: frozenset[Gap]  # gaps tested with the donors of their real fill (auto._hint_for)
    extrapolates: bool
    words: str  # the batch in words, for progress
    # "whole": the real fills, then every test round; a large batch is split into "real" and, once
    # that is in, one "tests" job per round carrying the real fills' donors (``follow_ups``)
    part: str = "whole"
    rounds: tuple[int, ...] = ()  # the test rounds of a "tests" job
    hints: tuple[tuple[int, tuple[str, ...]], ...] = ()  # a "tests" job's donors (marker, labels)

    @property
    def cost(self) -> int:
        """The job's share of the progress bar, in gap fills (as auto plans it: every round counts)."""
        n = {"whole": 1 + len(self.tests), "real": 1}.get(self.part, len(self.rounds))
        return len(self.gaps) * n


@dataclass
class CheapResult:
    job: CheapJob
    real: dict[Gap, FillOutcome]
    tests: dict[int, dict[Gap, FillOutcome]]  # by test round


def hints_of(job: CheapJob, real: Mapping[Gap, FillOutcome]) -> tuple[tuple[int, tuple[str, ...]], ...]:
    """The donors the real fills chose for body parts and long gaps, which their tests reuse
    (why: ``auto._Auto._hint_for``)."""
    return tuple(
        (g.marker, o.donors) for g in job.gaps if g in job.hinted and isinstance(o := real.get(g), GapFill) and o.donors
    )


def follow_ups(res: CheapResult) -> list[CheapJob]:
    """After a "real" job, its test rounds, one job each."""
    job = res.job
    if job.part != "real":
        return []
    hints = hints_of(job, res.real)
    return [replace(job, part="tests", rounds=(s,), hints=hints) for s in range(len(job.tests))]


class CheapRunner:
    """Runs ``CheapJob``s on one take (in whichever process holds it)."""

    def __init__(
        self, ctx: FillContext, options: FillOptions, runners: Mapping[str, MethodRunner], hider: Hider | None = None
    ):
        self.ctx, self.options, self.runners = ctx, options, runners
        self.hider = hider if hider is not None else Hider(ctx)  # auto shares its own: one copy of the take

    def run(self, job: CheapJob, say: Progress, cancel: Cancel) -> CheapResult:
        run, m = self.runners[job.method], job.method
        n_rounds = len(job.tests)
        rounds = {"tests": list(job.rounds), "whole": list(range(n_rounds))}.get(job.part, [])
        parts = (job.part != "tests") + len(rounds)
        if cancel():
            raise Cancelled()
        real: dict[Gap, FillOutcome] = {}
        if job.part != "tests":
            real = self._real(job, scaled(say, 0.0, 1 / parts, f"filling {job.words} with {m}: "), cancel)
        hints = hints_of(job, real) if job.part == "whole" else job.hints
        options = replace(self.options, values_only=True, classic=replace(self.options.classic, hints=hints))
        tests: dict[int, dict[Gap, FillOutcome]] = {}
        for n, s in enumerate(rounds, start=parts - len(rounds)):
            flat = [t for _, ts in job.tests[s] for t in ts]
            if not flat:
                tests[s] = {}
                continue
            if cancel():
                raise Cancelled()
            words = f"testing {m} near {job.words}, round {s + 1} of {n_rounds}: "
            round_say = scaled(say, n / parts, (n + 1) / parts, words)
            with self.hider.hidden(flat) as test_ctx:
                tests[s] = run_method(run, m, test_ctx, flat, options, round_say, cancel)
        return CheapResult(job, real, tests)

    def _real(self, job: CheapJob, say: Progress, cancel: Cancel) -> dict[Gap, FillOutcome]:
        run, m, gaps = self.runners[job.method], job.method, list(job.gaps)
        return real_fills(run, m, self.ctx, gaps, self.options, dict(job.one_sided), job.extrapolates, say, cancel)
