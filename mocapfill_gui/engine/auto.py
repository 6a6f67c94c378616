"""Method ``auto``: per gap group, the method that best recovers visible data hidden nearby.

Gaps that largely overlap in time are one group (a body part vanishing together). For each
group the same pattern of missing samples is laid over nearby frames where those markers were
seen, every candidate method fills the hidden stretch, and the method with the smallest mean
error on that known truth fills the real gap. All groups are tested at once, so each method
runs only once per test round (near and further out, before and after the gaps) however many
gaps the take has.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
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
)

log = logging.getLogger(__name__)
MIN_TEST_FRAMES = 6
TEST_ROUNDS = ((-1, False), (1, False), (-1, True), (1, True))  # (side, further out)


@dataclass
class Group:
    gaps: list[Gap]
    start: int
    stop: int

    @property
    def span(self) -> int:
        return self.stop - self.start


def group_gaps(gaps: list[Gap]) -> list[Group]:
    """Gaps that vanish together: linked when they overlap by at least half the shorter one.

    Chains of gaps that merely touch (scattered occlusions on many markers) stay apart, so each
    short occlusion is tested and chosen on its own instead of the whole take getting one method.
    """
    order = sorted(range(len(gaps)), key=lambda i: (gaps[i].start, gaps[i].stop))
    parent = list(range(len(gaps)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    active: list[int] = []
    for i in order:
        g = gaps[i]
        active = [j for j in active if gaps[j].stop > g.start]
        for j in active:
            h = gaps[j]
            overlap = min(g.stop, h.stop) - max(g.start, h.start)
            if overlap >= 0.5 * min(g.frames, h.frames):
                parent[root(i)] = root(j)
        active.append(i)
    members: dict[int, list[Gap]] = {}
    for i in order:
        members.setdefault(root(i), []).append(gaps[i])
    groups = [Group(m, min(g.start for g in m), max(g.stop for g in m)) for m in members.values()]
    return sorted(groups, key=lambda gr: (gr.start, gr.stop))


def _test_gaps(group: Group, shift: int, length: int) -> list[Gap]:
    """The group's pattern moved by ``shift`` frames, cut to its first ``length`` frames."""
    end = group.start + length
    out = []
    for g in group.gaps:
        a, b = g.start, min(g.stop, end)
        if a < b:
            out.append(Gap(g.marker, a + shift, b + shift))
    return out


def _fits(tests: list[Gap], visible: np.ndarray, used: np.ndarray) -> bool:
    n_frames = visible.shape[0]
    for t in tests:
        if t.start < 1 or t.stop > n_frames - 1:  # keep a visible border on both sides
            return False
        rows = slice(t.start - 1, t.stop + 1)
        if not visible[rows, t.marker].all() or used[rows, t.marker].any():
            return False
    return True


def place_tests(groups: list[Group], visible: np.ndarray, side: int, far: bool = False) -> dict[int, list[Gap]]:
    """For each group, hidden test gaps near it on ``side`` (-1 before, +1 after); ``far`` looks
    one step further out. Test gaps of different groups never share a marker's samples."""
    used = np.zeros(visible.shape, dtype=bool)
    placed: dict[int, list[Gap]] = {}
    for i, gr in enumerate(groups):
        length = gr.span
        while length >= MIN_TEST_FRAMES or length == gr.span:
            margins = (length // 2 + 5, length + 10, 2 * length + 20, 4 * length + 40)
            for margin in margins[2:] if far else margins[:3]:
                shift = side * (margin + (length if side < 0 else gr.span))
                tests = _test_gaps(gr, shift, length)
                if tests and _fits(tests, visible, used):
                    placed[i] = tests
                    for t in tests:
                        used[t.start - 1 : t.stop + 1, t.marker] = True
                    break
            if i in placed or length <= MIN_TEST_FRAMES:
                break
            length //= 2
    return placed


def _run(
    runner: MethodRunner, method: str, ctx: FillContext, gaps: list[Gap], options: FillOptions, cancel: Cancel
) -> dict[Gap, FillOutcome]:
    if not gaps:
        return {}
    try:
        outcomes = runner(ctx, gaps, replace(options, method=method), lambda f, m: None, cancel)
    except Cancelled:
        raise
    except MocapfillError as e:  # e.g. a prior that cannot serve this take: out of the running
        log.info("auto: %s cannot take part: %s", method, e)
        return {g: Unfillable(g, method, f"{method} failed: {e}") for g in gaps}
    except Exception as e:  # a bug in one method must not cost the others; logged with its traceback
        log.exception("auto: %s failed", method)
        return {g: Unfillable(g, method, f"{method} failed: {type(e).__name__}: {e}") for g in gaps}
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


def run_auto(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress,
    cancel: Cancel,
    *,
    runners: Mapping[str, MethodRunner],
) -> list[FillOutcome]:
    """``runners``: the candidate methods by name (the registry passes its own)."""
    candidates = tuple(options.auto.candidates)
    unknown = [c for c in candidates if c not in runners]
    if unknown:
        raise ValueError(f"auto cannot try {', '.join(unknown)}; it chooses among {', '.join(runners)}")
    groups = group_gaps(gaps)
    visible = ~np.isnan(ctx.positions).any(axis=2)
    rounds = TEST_ROUNDS[: options.auto.rounds]
    errors = np.full((len(groups), len(candidates), len(rounds)), np.inf)
    tested_frames = np.zeros((len(groups), len(rounds)), dtype=int)
    steps = (len(rounds) + 1) * len(candidates)
    step = 0
    for s, (side, far) in enumerate(rounds):
        placed = place_tests(groups, visible, side, far)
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
            out = _run(runners[method], method, test_ctx, all_tests, options, cancel)
            for i, tests in placed.items():
                errors[i, c, s] = _rmse(out, tests, ctx.positions)
                tested_frames[i, s] = max(t.frames for t in tests)
            step += 1
    # every candidate also fills the real gaps: a method that cannot is out, and its own
    # quality estimate counts as one more test round
    real: list[dict[Gap, FillOutcome]] = []
    for method in candidates:
        if cancel():
            raise Cancelled()
        progress(min(0.99, step / steps), f"filling with {method}")
        real.append(_run(runners[method], method, ctx, gaps, options, cancel))
        step += 1
    results: dict[Gap, FillOutcome] = {}
    for i, gr in enumerate(groups):
        own = np.array([_own_estimate(real[c], gr.gaps) for c in range(len(candidates))])
        score = _combined(errors[i], own)
        if not np.isfinite(score).any():
            for g in gr.gaps:
                reasons = "; ".join(
                    f"{m}: {o.reason}"
                    for m, o in ((m, real[c][g]) for c, m in enumerate(candidates))
                    if isinstance(o, Unfillable)
                )
                results[g] = Unfillable(g, "auto", f"no method could fill this gap ({reasons})")
            continue
        best = int(np.argmin(score))
        for g in gr.gaps:
            chosen = real[best][g]
            assert isinstance(chosen, GapFill)  # a method that left any gap of the group unfilled scores inf
            results[g] = _annotate(chosen, candidates, errors[i], own, score, tested_frames[i], best)
    return [results[g] for g in gaps]


def _own_estimate(outcomes: dict[Gap, FillOutcome], gaps: list[Gap]) -> float:
    """Frame-weighted RMS of a method's own quality estimates; inf when it cannot fill a gap."""
    outs = [o for o in (outcomes[g] for g in gaps) if isinstance(o, GapFill)]
    if len(outs) < len(gaps):
        return float("inf")
    q = [(o.quality, o.gap.frames) for o in outs if o.quality is not None and np.isfinite(o.quality)]
    if not q:
        return float("nan")
    return float(np.sqrt(sum(v * v * n for v, n in q) / sum(n for _, n in q)))


def _combined(test_errors: np.ndarray, own: np.ndarray) -> np.ndarray:
    """Mean of the test rounds some method passed, and the method's own estimate.

    A method that failed a test round or cannot fill the real gap scores inf.
    """
    rounds = np.isfinite(test_errors).any(axis=0)  # rounds in which any method succeeded
    cols = [test_errors[:, rounds], own[:, None]]
    table = np.concatenate(cols, axis=1)
    finite = np.where(np.isnan(table), 0.0, table)
    counts = (~np.isnan(table)).sum(axis=1)
    score = np.where(counts > 0, finite.sum(axis=1) / np.maximum(counts, 1), np.inf)
    score[np.isinf(own)] = np.inf
    return score


def _annotate(
    o: GapFill, candidates, errs: np.ndarray, own: np.ndarray, score: np.ndarray, frames: np.ndarray, chosen: int
) -> GapFill:
    def num(v):
        return round(float(v), 2) if np.isfinite(v) else None

    shown = {m: num(v) for m, v in zip(candidates, score)}
    ranked = ", ".join(
        f"{m} {e:.1f}" for m, e in sorted(((m, e) for m, e in shown.items() if e is not None), key=lambda x: x[1])
    )
    n_tests = int(np.isfinite(errs).any(axis=0).sum())
    if n_tests:
        basis = (
            f"auto: mean RMS error recovering up to {int(frames.max())} hidden nearby frames in {n_tests} test(s), "
            f"with each method's own estimate ({ranked})"
        )
    else:
        basis = f"auto: no nearby stretch could be tested; methods' own estimates ({ranked})"
    params = dict(
        o.params,
        chosen=o.method,
        scores=shown,
        test_errors={m: [num(v) for v in row] for m, row in zip(candidates, errs)},
        own_estimates={m: num(v) for m, v in zip(candidates, own)},
    )
    return replace(o, method=f"auto:{o.method}", params=params, quality=shown[candidates[chosen]], quality_basis=basis)
