"""Method ``auto``: per gap group, the method that best recovers visible data hidden nearby.

Gaps that overlap in time are one group (a body part vanishing together). For each group the
same pattern of missing samples is laid over nearby frames where those markers were seen,
every candidate method fills the hidden stretch, and the method with the smallest error on
that known truth fills the real gap. All groups are tested at once, so each method runs only
twice (a test before and one after the gaps) however many gaps the take has.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.fill_types import (
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    GapFill,
    Unfillable,
)

CANDIDATES = ("prior", "rigid", "pattern", "spline", "linear")
MIN_TEST_FRAMES = 6


@dataclass
class Group:
    gaps: list[Gap]
    start: int
    stop: int

    @property
    def span(self) -> int:
        return self.stop - self.start


def group_gaps(gaps: list[Gap]) -> list[Group]:
    """Connected components of gaps that overlap in time."""
    groups: list[Group] = []
    for g in sorted(gaps, key=lambda g: (g.start, g.stop)):
        if groups and g.start < groups[-1].stop:
            last = groups[-1]
            last.gaps.append(g)
            last.stop = max(last.stop, g.stop)
        else:
            groups.append(Group([g], g.start, g.stop))
    return groups


def _test_gaps(group: Group, shift: int, length: int) -> list[Gap]:
    """The group's pattern moved by ``shift`` frames, cut to its first ``length`` frames."""
    end = group.start + length
    out = []
    for g in group.gaps:
        a, b = g.start, min(g.stop, end)
        if a < b:
            out.append(Gap(g.marker, a + shift, b + shift))
    return out


def _fits(tests: list[Gap], visible: np.ndarray, used: np.ndarray, n_frames: int) -> bool:
    for t in tests:
        if t.start < 1 or t.stop > n_frames - 1:  # keep a visible border on both sides
            return False
        if not visible[t.start - 1 : t.stop + 1, t.marker].all() or used[t.start - 1 : t.stop + 1].any():
            return False
    return True


def place_tests(groups: list[Group], visible: np.ndarray, side: int) -> dict[int, list[Gap]]:
    """For each group, hidden test gaps near it on ``side`` (-1 before, +1 after), not overlapping."""
    n_frames = visible.shape[0]
    used = np.zeros(n_frames, dtype=bool)
    for gr in groups:
        used[gr.start : gr.stop] = True
    placed: dict[int, list[Gap]] = {}
    for i, gr in enumerate(groups):
        length = gr.span
        while length >= MIN_TEST_FRAMES or length == gr.span:
            for margin in (length // 2 + 5, length + 10, 2 * length + 20):
                shift = side * (margin + (length if side < 0 else gr.span))
                tests = _test_gaps(gr, shift, length)
                if tests and _fits(tests, visible, used, n_frames):
                    placed[i] = tests
                    for t in tests:
                        used[t.start - 1 : t.stop + 1] = True
                    break
            if i in placed or length <= MIN_TEST_FRAMES:
                break
            length //= 2
    return placed


def _run(method: str, ctx: FillContext, gaps: list[Gap], options: FillOptions, cancel) -> dict[Gap, FillOutcome]:
    from mocapfill_gui.engine.fill import method_runner

    if not gaps:
        return {}
    try:
        outcomes = method_runner(method)(ctx, gaps, replace(options, method=method), lambda f, m: None, cancel)
    except Cancelled:
        raise
    except Exception as e:  # a method that fails outright is out of the running, not fatal
        return {g: Unfillable(g, method, f"{method} failed: {e}") for g in gaps}
    return {o.gap: o for o in outcomes}


def _rmse(outcomes: dict[Gap, FillOutcome], tests: list[Gap], truth: np.ndarray) -> float:
    sq, n = 0.0, 0
    for t in tests:
        o = outcomes.get(t)
        if not isinstance(o, GapFill):
            return float("inf")
        d = o.values - truth[t.start : t.stop, t.marker]
        sq += float((d**2).sum())
        n += t.frames
    return float(np.sqrt(sq / n)) if n else float("inf")


def run_auto(ctx: FillContext, gaps: list[Gap], options: FillOptions, progress, cancel) -> list[FillOutcome]:
    candidates = tuple(options.extra.get("auto_candidates", CANDIDATES))
    groups = group_gaps(gaps)
    visible = ~np.isnan(ctx.positions).any(axis=2)
    errors = np.full((len(groups), len(candidates), 2), np.inf)
    tested_frames = np.zeros((len(groups), 2), dtype=int)
    steps = 2 * len(candidates) + len(candidates)
    step = 0
    for s, side in enumerate((-1, 1)):
        placed = place_tests(groups, visible, side)
        hidden = ctx.positions.copy()
        for tests in placed.values():
            for t in tests:
                hidden[t.start : t.stop, t.marker] = np.nan
        test_ctx = replace(ctx, positions=hidden)
        all_tests = [t for tests in placed.values() for t in tests]
        for c, method in enumerate(candidates):
            if cancel():
                raise Cancelled()
            progress(step / steps, f"testing {method} near the gaps")
            out = _run(method, test_ctx, all_tests, options, cancel)
            for i, tests in placed.items():
                errors[i, c, s] = _rmse(out, tests, ctx.positions)
                tested_frames[i, s] = max(t.frames for t in tests)
            step += 1
    # mean over the sides that were tested; a method that failed a test is ranked last
    tested = np.isfinite(errors).any(axis=1)  # (groups, sides) where some method succeeded
    penalised = np.where(np.isinf(errors), 1e12, errors)
    n_sides = np.maximum(tested.sum(axis=1), 1)[:, None]
    mean_err = (penalised * tested[:, None, :]).sum(axis=2) / n_sides
    mean_err[~tested.any(axis=1)] = np.inf
    order = {i: list(np.argsort(mean_err[i], kind="stable")) if tested[i].any() else list(range(len(candidates))) for i in range(len(groups))}
    results: dict[Gap, FillOutcome] = {}
    pending = {i: 0 for i in range(len(groups))}
    while pending:
        by_method: dict[int, list[int]] = {}
        for i, rank in pending.items():
            by_method.setdefault(order[i][rank], []).append(i)
        next_pending = {}
        for c, idx in by_method.items():
            if cancel():
                raise Cancelled()
            method = candidates[c]
            progress(min(0.99, step / steps), f"filling with {method}")
            out = _run(method, ctx, [g for i in idx for g in groups[i].gaps], options, cancel)
            for i in idx:
                outs = [out[g] for g in groups[i].gaps]
                if all(isinstance(o, GapFill) for o in outs) or pending[i] + 1 >= len(candidates):
                    for o in outs:
                        results[o.gap] = _annotate(o, candidates, mean_err[i], tested_frames[i], c) if isinstance(o, GapFill) else o
                else:
                    next_pending[i] = pending[i] + 1
            step += 1
        pending = next_pending
    return [results[g] if g in results else Unfillable(g, "auto", "no method could fill this gap") for g in gaps]


def _annotate(o: GapFill, candidates, errs: np.ndarray, frames: np.ndarray, chosen: int) -> GapFill:
    shown = {m: (round(float(e), 2) if np.isfinite(e) and e < 1e11 else None) for m, e in zip(candidates, errs)}
    test_err = shown[candidates[chosen]]
    if test_err is None:
        basis = f"auto: no nearby stretch could be tested; {o.method} was the first method able to fill"
        quality = o.quality
    else:
        ranked = ", ".join(f"{m} {e:.1f}" for m, e in sorted(((m, e) for m, e in shown.items() if e is not None), key=lambda x: x[1]))
        basis = f"auto: RMS error when recovering {int(frames.max())} hidden nearby frames ({ranked})"
        quality = test_err
    params = dict(o.params, chosen=o.method, test_errors=shown)
    return replace(o, method=f"auto:{o.method}", params=params, quality=quality, quality_basis=basis)
