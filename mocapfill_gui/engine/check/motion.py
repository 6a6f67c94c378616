"""Jumps in a marker's trajectory: robust outliers of its acceleration.

Markers move smoothly at 100-200 Hz: a second difference of a few millimetres is a fast motion, and
one of several centimetres is a sample that does not belong (a ghost took the label, two labels
swapped). Each marker's own scale is the median of its second differences over the take, which the
few faulty frames do not move, so an acrobat's feet and a resting head are judged each by their own
motion; a floor keeps a take smoothed to the micrometre from calling every wobble a jump.
"""

from __future__ import annotations

import numpy as np

from mocapfill_gui.engine.check.ties import penalty

ACC_FLOOR_MM = 1.0  # no marker's acceleration scale is taken as below this (mm per frame^2)
JUMP_Z = 2.5  # a second difference this many scales costs log(2)


def acc_scale(pos: np.ndarray) -> np.ndarray:
    """(C,) each marker's typical second difference (median norm, mm), floored."""
    a = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=2)
    with np.errstate(all="ignore"):
        med = np.nanmedian(a, axis=0) if a.size else np.full(pos.shape[1], np.nan)
    return np.maximum(np.where(np.isfinite(med), med, ACC_FLOOR_MM), ACC_FLOOR_MM)


def jump_cost(acc: np.ndarray, scale) -> np.ndarray:
    """Cost of second differences ``acc`` (..., 3) for a marker of this scale (or markers of these
    scales, broadcast against ``acc``'s leading axes); 0 where unknown."""
    return penalty(np.linalg.norm(acc, axis=-1) / (scale * JUMP_Z / 3.0))
