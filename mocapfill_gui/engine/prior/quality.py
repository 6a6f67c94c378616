"""How wrong a prior fill probably is, from the neighbours' disagreement.

The spread of the k aligned neighbours around their weighted mean says how uncertain the
pose target is, but two things the raw spread does not know were measured on
benchmarks/calibration.py (leave-one-actor-out, 1128 gaps x 7 settings):

- it grows with k (the k nearest of a larger k are further apart): the true error over the
  spread went from ~3.5 at k = 4 to ~0.7 at k = 64, about (32 / k)^0.55;
- next to a known border the solve is held by the data itself: the error of a 0.1 s gap
  was ~0.02 of the spread, of a 2 s gap ~1. Per frame, the spread is scaled by
  min(1, d / BORDER_S)^BORDER_POWER, d the time to the nearest known sample.

Fitted (log ratio, least squares, each row of the benchmark weighted alike so the ~1000 short
scattered gaps do not drown the body parts): SCALE 1.404, K_POWER 0.550, BORDER_S 0.274,
BORDER_POWER 1.055. Before, with a flat 1.3 x spread, 23 % of the gaps had their true error
within 0.5-2x the estimate at k = 32 (71 % too cautious, mostly short gaps), 29 % at k = 8;
both arms 2 s at k = 4 / 8: 33 / 36 %. Short scattered gaps stay the weak point: the spread
says little about them (two hold-out tests of one short gap agree within 2x only 54 % of
the time: benchmarks/README.md, "Calibration").

So the estimate a user sees is measured too (``holdout.py``: the gaps' pattern hidden just
before and just after, filled with the same settings): for a lone or short gap it is
LONE_SCALE x that test error (``combined``); a body part keeps the spread's estimate and is not
tested (``holdout.lone_gaps`` decides which is which, once). Fitted leave-one-actor-out on
benchmarks/calibration.py --quick: LONE_SCALE came out 0.8, 0.8, 0.9 with each actor left out.
Short scattered gaps stay below 80 % within 0.5-2x:
two tests of the same gap agree within 2x only 54 % of the time (the note of the calib
branch), which bounds any estimate measured nearby.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mocapfill_gui.engine.api import Evidence, GapFill
from mocapfill_gui.engine.fill_meta import PriorHoldOut, PriorParams

SCALE = 1.404
K_POWER = 0.550
BORDER_S = 0.274
BORDER_POWER = 1.055


def frames_to_data(n: int, has_before: bool, has_after: bool) -> np.ndarray:
    """(n,) frames from each frame of a gap to the nearest known sample (inf on a side with none)."""
    i = np.arange(n, dtype=float)
    d = np.full(n, np.inf)
    if has_before:
        d = np.minimum(d, i + 1)
    if has_after:
        d = np.minimum(d, n - i)
    return d


def border_taper(n: int, has_before: bool, has_after: bool, rate: float) -> np.ndarray:
    """(n,) share of the neighbours' spread each frame of a gap keeps, by its time to the data."""
    d = frames_to_data(n, has_before, has_after)
    if not np.isfinite(d).any():
        return np.ones(n)
    return np.minimum(1.0, d / (BORDER_S * rate)) ** BORDER_POWER


def expected_error(spread: np.ndarray, k: int, has_before: bool, has_after: bool, rate: float) -> float:
    """Estimated RMS error of a fill over its gap, from the per-frame spread (any length unit)."""
    taper = border_taper(len(spread), has_before, has_after, rate)
    return float(SCALE * (32.0 / max(int(k), 1)) ** K_POWER * np.sqrt(np.mean((spread * taper) ** 2)))


SPREAD_BASIS = (
    "spread of the k aligned database neighbours around their weighted mean, scaled for k and "
    "faded towards the gap's known borders (RMS over the gap), as calibrated leave-one-actor-out"
)

METHOD_WORDS = "prior (same settings)"
HOLDOUT_SHARE = 0.35  # of a prior run's progress bar: the hold-out run fills about as many frames again
# measured on benchmarks/calibration.py (leave-one-actor-out, see the note of the calib branch):
LONE_SCALE = 0.8  # a gap's error over its hold-out error, for a gap that vanishes alone (or briefly)
PART_MIN_S = 1.0  # a group of PART_MIN_MARKERS gaps or more this long is a body part: the spread is calibrated
PART_MIN_MARKERS = 3  # there (two scattered occlusions that overlap are not: the spread was 10x off for them)
HOLDOUT_GROWTH = 1.0  # a test shorter than its gap: its error scaled by (length ratio)^this


def is_body_part(together: int, span: int, rate: float) -> bool:
    """A group of gaps whose error the neighbours' spread estimates well (no hold-out needed)."""
    return together >= PART_MIN_MARKERS and span >= PART_MIN_S * rate


def combined(test_error: float, gap_frames: int, test_frames: float) -> float:
    """A lone or short gap's estimate from its hold-out error: ``LONE_SCALE`` x the test error,
    scaled up when the tests were shorter than the gap, so it never drops when the test gets worse
    (the spread says little there; the test follows k and the weights)."""
    err = test_error * max(1.0, gap_frames / max(test_frames, 1.0)) ** HOLDOUT_GROWTH
    return float(LONE_SCALE * err)


def with_holdout(o: GapFill, measured) -> GapFill:
    """``o`` with its quality from the hold-out test (``holdout.Holdout``), when it has one
    (a one-sided gap keeps the spread's: a test has both borders, the gap does not)."""
    if measured is None or not isinstance(o.params, PriorParams) or not o.params.two_borders:
        return o
    per_test = measured.frames / max(measured.tests, 1)
    q = combined(measured.error, o.gap.frames, per_test)
    params = replace(o.params, holdout=PriorHoldOut(measured.error, per_test, measured.tests))
    what = f"RMS error of these prior settings on this pattern hidden nearby ({measured.tests} stretch(es))"
    basis = f"{LONE_SCALE:g} x the {what}, as calibrated leave-one-actor-out"
    evidence = Evidence(METHOD_WORDS, measured.fills, f"the estimate is {LONE_SCALE:g} x their RMS error")
    return replace(o, quality=q, quality_basis=basis, params=params, evidence=evidence)
