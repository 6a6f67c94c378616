"""How ``auto`` scores its candidates: test-round errors, own estimates, and what it records.

A group's score per method is the mean of its test-round errors (rounds some method passed)
and its own quality estimate; the lowest wins. The chosen fill carries that group figure
and, per marker, the same mean over that marker's own test stretches and its own estimate,
so the review can show one number for the body part and one for each marker.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOutcome, GapFill
from mocapfill_gui.engine.fill_meta import AUTO, AutoChoice, MethodScore, Skip


def rmse_by_marker(outcomes: Mapping[Gap, FillOutcome], tests: list[Gap], truth: np.ndarray) -> dict[int, float]:
    """RMS error of each test gap's fill against the truth, by marker (inf where unfilled)."""
    out: dict[int, float] = {}
    for t in tests:
        o = outcomes.get(t)
        if not isinstance(o, GapFill):
            out[t.marker] = float("inf")
            continue
        d = o.values - truth[t.start : t.stop, t.marker]
        out[t.marker] = float(np.sqrt((d**2).sum() / t.frames))
    return out


def _comparable(o: GapFill) -> float | None:
    """A method's own estimate as auto weighs it: the classic methods' figure before their
    calibration (``quality_uncalibrated``), which sits beside auto's raw test errors. With the
    calibrated figures auto chose worse (benchmarks/accuracy.py, 9 cases a row: left leg 4 s
    159.3 -> 185.4 mm, head 4 s 39.8 -> 43.4, scattered 35.6 -> 36.1); the user is shown the
    calibrated one."""
    raw = o.params.uncalibrated if o.params is not None else None
    return float(raw) if raw is not None else o.quality


def own_estimate(outcomes: Mapping[Gap, FillOutcome], gaps: list[Gap]) -> float:
    """Frame-weighted RMS of a method's own quality estimates; inf when it cannot fill a gap."""
    outs = [o for o in (outcomes.get(g) for g in gaps) if isinstance(o, GapFill)]
    if len(outs) < len(gaps):
        return float("inf")
    pairs = [(_comparable(o), o.gap.frames) for o in outs]
    q = [(v, n) for v, n in pairs if v is not None and np.isfinite(v)]
    if not q:
        return float("nan")
    return float(np.sqrt(sum(v * v * n for v, n in q) / sum(n for _, n in q)))


def combined(test_errors: np.ndarray, own: np.ndarray) -> np.ndarray:
    """Mean of the test rounds some method passed, and the method's own estimate.

    A method that failed a test round or cannot fill the real gap scores inf.
    """
    rounds = np.isfinite(test_errors).any(axis=0)  # rounds in which any method succeeded
    table = np.concatenate([test_errors[:, rounds], own[:, None]], axis=1)
    finite = np.where(np.isnan(table), 0.0, table)
    counts = (~np.isnan(table)).sum(axis=1)
    score = np.where(counts > 0, finite.sum(axis=1) / np.maximum(counts, 1), np.inf)
    score[np.isinf(own)] = np.inf
    return score


def marker_scores(
    by_marker: Mapping[tuple[int, int, int], Mapping[int, float]],
    real: Mapping[Gap, FillOutcome],
    group: int,
    method: int,
    n_rounds: int,
    gaps: list[Gap],
) -> dict[int, float]:
    """Per marker of the group: mean of its test errors (where finite) and its own estimate."""
    out: dict[int, float] = {}
    for g in gaps:
        vals = [by_marker.get((group, method, s), {}).get(g.marker, np.inf) for s in range(n_rounds)]
        vals = [v for v in vals if np.isfinite(v)]
        o = real.get(g)
        if isinstance(o, GapFill) and o.quality is not None and np.isfinite(o.quality):
            vals.append(float(o.quality))
        if vals:
            out[g.marker] = float(np.mean(vals))
    return out


def _num(v) -> float | None:
    return round(float(v), 2) if np.isfinite(v) else None


def annotate(
    o: GapFill,
    candidates: Sequence[str],
    errs: np.ndarray,
    own: np.ndarray,
    score: np.ndarray,
    frames: np.ndarray,
    chosen: int,
    per_marker: Mapping[int, float],
    skipped: Sequence[Skip],
) -> GapFill:
    """The chosen fill as auto hands it over: its method (``o``'s, chosen by auto), the scores, and why."""
    shown = {m: _num(v) for m, v in zip(candidates, score)}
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
    for skip in skipped:
        if skip.method != candidates[chosen] or not skip.forced:  # the forced choice needs no excuse
            basis += f"; {skip.method} {skip.words}"
    group_quality = shown[candidates[chosen]]
    quality = per_marker.get(o.gap.marker)
    scores = tuple(
        MethodScore(m, shown[m], _num(mine), tuple(_num(v) for v in row)) for m, row, mine in zip(candidates, errs, own)
    )
    if quality is None:
        quality = group_quality
    choice = AutoChoice(scores, group_quality, tuple(skipped))
    return replace(o, ref=o.ref.chosen_by(AUTO), auto=choice, quality=quality, quality_basis=basis)
