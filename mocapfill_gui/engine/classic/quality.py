"""How wrong a classic fill probably is: run the same method on visible data hidden on purpose.

A technician trusts a number that was measured on this take more than a rule of thumb. So
the quality of a linear, spline or pattern fill is the RMS error the same method makes on
stretches of the same length cut out of the visible data nearest the gap, where the truth
is known. When the take has no visible stretch that long, the longest testable stretch is
used and its error scaled up by the method's growth law (chord error grows with the
square of the duration, a drifting offset roughly linearly); the basis text says so.

Measured on benchmarks/calibration.py (every gap of its rows, fitted leave-one-actor-out):
the hidden stretches' error runs ~1.25x above the real gaps' (median true / estimate 0.78-0.85
for linear, pattern, spline), so the estimate is ``HOLDOUT_SCALE`` x it; the fitted factor was
0.8-0.85 whichever actor was left out. A rigid fill is not tested this way (its donors'
scatter is the measure, ``rigid_quality``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mocapfill_gui.core.gaps import runs
from mocapfill_gui.engine.api import EVIDENCE_MAX_TESTS, Evidence, FillError, LocalTest
from mocapfill_gui.engine.classic.donors import TakeView
from mocapfill_gui.engine.fill_meta import HoldOut

N_TESTS = 6  # hidden stretches per gap
HOLDOUT_SCALE = 0.8
# rigid: the scatter of the marker in its donors' frame sets the error of a long gap, but a short
# one is held by its borders: the scatter counts in proportion to the gap's length up to
# RIGID_SCATTER_S, and the change of the carried offset with RIGID_DRIFT_SHARE. Fitted leave-one-
# actor-out (0.5-0.8 s and 0.75-1.25 power in the three folds): 39 % -> 69 % of the gaps within
# 0.5-2x (before, scatter and half the drift: 59 % too cautious, short scattered gaps)
RIGID_SCATTER_S = 0.67
RIGID_DRIFT_SHARE = 0.25
MIN_TEST_FRAMES = 3

StretchFill = Callable[[int, int], np.ndarray]
"""fill(start, stop) -> (stop - start, 3) values for a hidden stretch."""
StretchFills = Callable[[list[int], int], list[np.ndarray]]
"""fill_many(starts, length) -> the values of each stretch start .. start + length."""


def _valid_starts(ok: np.ndarray, length: int, pad: int) -> np.ndarray:
    """Starts s where ``ok`` holds on [s - pad, s + length + pad)."""
    n = ok.size
    span = length + 2 * pad
    if span > n:
        return np.zeros(0, dtype=int)
    cs = np.concatenate(([0], np.cumsum(ok, dtype=np.int64)))
    full = (cs[span:] - cs[:-span]) == span  # window starting at i = s - pad
    return np.flatnonzero(full) + pad


def _nearest_disjoint(starts: np.ndarray, length: int, centre: float, k: int) -> list[int]:
    if starts.size == 0:
        return []
    dist = np.abs(starts + length / 2.0 - centre)
    free = np.ones(starts.size, dtype=bool)
    chosen: list[int] = []
    for _ in range(k):
        if not free.any():
            break
        i = int(np.argmin(np.where(free, dist, np.inf)))
        s = int(starts[i])
        chosen.append(s)
        free &= np.abs(starts - s) >= length
    return chosen


NEAR_FRAMES = 2048  # first search window around the gap (each side); grown 4x until the answer is sure


def _tests_near(ok: np.ndarray, length: int, pad: int, centre: float, k: int) -> list[int] | None:
    """``_nearest_disjoint(_valid_starts(ok, length, pad), ...)``, found in a window around the
    gap that grows until no start outside it could have been chosen; None if the take has no
    valid start at all. The same starts as the whole-take search, at a cost that does not grow
    with the take (a whole-take search per gap and method made long takes quadratic)."""
    n = ok.size
    half = max(NEAR_FRAMES, 4 * k * (length + 2 * pad))
    while True:
        lo, hi = max(0, int(centre - half)), min(n, int(centre + half) + 1)
        starts = _valid_starts(ok[lo:hi], length, pad) + lo
        if lo == 0 and hi == n:
            return _nearest_disjoint(starts, length, centre, k) if starts.size else None
        chosen = _nearest_disjoint(starts, length, centre, k)
        # a start missed by the window lies beyond lo + pad or hi - length - pad
        missed = min(
            centre - (lo + pad) + length / 2.0 if lo > 0 else np.inf,
            (hi - length - pad) + length / 2.0 - centre if hi < n else np.inf,
        )
        if len(chosen) == k and all(abs(s + length / 2.0 - centre) <= missed for s in chosen):
            return chosen
        half *= 4


def _longest_testable(ok: np.ndarray, pad: int) -> int:
    return max((b - a for a, b in runs(ok)), default=0) - 2 * pad


def holdout_quality(
    view: TakeView,
    marker: int,
    ok: np.ndarray,
    length: int,
    pad: int,
    centre: float,
    fill: StretchFill,
    growth: float,
    method_words: str,
    keep: list[LocalTest] | None = None,
    fill_many: StretchFills | None = None,
) -> tuple[float | None, str, HoldOut | None]:
    """(estimated RMS error, basis in words, the tests behind it) for a fill of ``length`` frames.

    ``ok`` marks frames where the method's needs are met (target and donors visible);
    ``pad`` is how many visible frames each hidden stretch needs on both sides. The tests'
    fills are appended to ``keep`` when given (the fill's evidence, ``evidence``).
    ``fill_many``, if given, fills all the stretches at once with the same values as ``fill``
    one by one; if it refuses, each stretch is filled (or refused) alone.
    """
    truth = view.positions[:, marker]
    test_len = length
    chosen = _tests_near(ok, length, pad, centre, N_TESTS)
    if chosen is None:
        test_len = min(length - 1, _longest_testable(ok, pad))
        if test_len < MIN_TEST_FRAMES:
            return (
                None,
                f"not estimated: no visible stretch of {view.label(marker)} long enough to test {method_words} on",
                None,
            )
        chosen = _tests_near(ok, test_len, pad, centre, N_TESTS) or []
    errs = []
    together = None
    if fill_many is not None and chosen:
        try:
            together = fill_many(chosen, test_len)
        except (FillError, ValueError, np.linalg.LinAlgError):
            together = None
    for i, s in enumerate(chosen):
        if together is not None:
            est = together[i]
        else:
            try:
                est = fill(s, s + test_len)
            except (FillError, ValueError, np.linalg.LinAlgError):  # a refused stretch tells nothing about the gap
                continue
        errs.append(np.mean(np.sum((est - truth[s : s + test_len]) ** 2, axis=1)))
        if keep is not None and len(keep) < EVIDENCE_MAX_TESTS:
            where = f"hold-out {len(errs)}: {'before' if s < centre else 'after'} the gap"
            keep.append(LocalTest(s, s + test_len, np.asarray(est, np.float32), float(np.sqrt(errs[-1])), where))
    if not errs:
        return None, f"not estimated: {method_words} could not be tested near the gap", None
    rms = HOLDOUT_SCALE * float(np.sqrt(np.mean(errs)))
    # auto compares methods on the uncalibrated figure: it sits beside its own (raw) test errors
    if test_len == length:
        basis = (
            f"{HOLDOUT_SCALE:g} x the RMS error of {method_words} on {len(errs)} visible stretch(es) of the same "
            f"length ({length} frames) hidden from {view.label(marker)} near the gap, as calibrated"
        )
        return rms, basis, HoldOut(len(errs), int(test_len), rms / HOLDOUT_SCALE)
    scaled = rms * (length / test_len) ** growth
    basis = (
        f"{HOLDOUT_SCALE:g} x the RMS error of {method_words} on {len(errs)} hidden visible stretch(es) of "
        f"{test_len} frames (none as long as the gap's {length}), scaled by (length ratio)^{growth:g}; a rough estimate"
    )
    return float(scaled), basis, HoldOut(len(errs), int(test_len), scaled / HOLDOUT_SCALE)


def evidence(method: str, tests: list[LocalTest], length: int) -> Evidence:
    """A hold-out estimate's tests as a fill's evidence; says so when they are shorter than the gap."""
    if not tests:
        return Evidence(method, (), f"no visible stretch near the gap could be hidden and filled with {method}")
    n = tests[0].stop - tests[0].start
    note = f"the estimate is {HOLDOUT_SCALE:g} x their RMS error, as calibrated"
    if n != length:
        note = f"stretches of {n} frames (the gap has {length}); the estimate scales their error up"
    return Evidence(method, tuple(tests), note)


def rigid_uncalibrated(scatter: float, drift: float) -> float:
    """The rigid estimate before calibration (scatter and half the drift): what auto's selection
    was measured with; with the calibrated figure auto chose worse (left leg 4 s 159 -> 185 mm)."""
    return float(np.hypot(scatter, drift / 2))


def rigid_quality(scatter: float, drift: float, frames: int, rate: float) -> float:
    """Estimated RMS error of a rigid fill from the marker's scatter in its donors' frame next to
    the gap and the change of its carried offset across it (``RIGID_*`` above)."""
    reach = min(1.0, frames / max(RIGID_SCATTER_S * rate, 1.0))
    return float(np.hypot(scatter * reach, RIGID_DRIFT_SHARE * drift))
