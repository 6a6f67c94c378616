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
says little about them (see the note of issue 9).
"""

from __future__ import annotations

import numpy as np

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


BASIS = (
    "spread of the k aligned database neighbours around their weighted mean, scaled for k and "
    "faded towards the gap's known borders (RMS over the gap), as calibrated leave-one-actor-out"
)
