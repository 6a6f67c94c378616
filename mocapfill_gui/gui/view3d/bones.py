"""The stick figure of one frame, drawn so a fill can be judged by its bones.

Sticks between seen markers are the actor's; a stick with a filled end is drawn in the fill's
state colour (candidate orange, accepted green) and wider, so the filled limb reads as a limb.
Where such a stick is longer or shorter than that pair's median length in the take (the
recorded samples only) by more than the tolerance, it is red: a forearm that grew by 15 % or
an elbow folded the wrong way shows at a glance. Seen sticks are never red: their length is
the recording's, and skin and joints make some pairs vary on their own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mocapfill_gui.core.skeleton import length_deviation
from mocapfill_gui.gui.style import ACCEPTED_RGBA, BONE_BAD_RGBA, CANDIDATE_RGBA, STICK

NO_FILL, CANDIDATE_FILL, ACCEPTED_FILL = 0, 1, 2  # values of a frame's fill kind per marker
BONE_TOLERANCE = 0.10  # default: a filled stick off its median length by more than 10 % is red


def _empty() -> np.ndarray:
    return np.zeros((0, 3), np.float32)


@dataclass
class Figure:
    """One frame's sticks as GL 'lines' segments, with a colour per vertex."""

    seen: np.ndarray = field(default_factory=_empty)  # (2n, 3) sticks between seen markers
    seen_rgba: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    filled: np.ndarray = field(default_factory=_empty)  # (2n, 3) sticks with a filled end
    filled_rgba: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    filled_sticks: list[int] = field(default_factory=list)  # indices into the stick list
    red: list[int] = field(default_factory=list)  # filled sticks off their median length


def figure(
    pose: np.ndarray,
    sticks: np.ndarray,
    kind: np.ndarray,
    medians: np.ndarray | None,
    tolerance: float,
    marker_rgba: np.ndarray | None = None,
) -> Figure:
    """``pose`` (M, 3) in mm, ``kind`` (M,) fill kinds, ``medians`` (n_sticks,) in mm;
    ``marker_rgba`` (M, 4): per-actor colours for seen sticks (None: one colour)."""
    out = Figure()
    if len(sticks) == 0:
        return out
    a, b = pose[sticks[:, 0]], pose[sticks[:, 1]]
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    fill_end = (kind[sticks[:, 0]] != NO_FILL) | (kind[sticks[:, 1]] != NO_FILL)
    seen, filled = ok & ~fill_end, ok & fill_end
    out.seen = np.stack([a[seen], b[seen]], axis=1).reshape(-1, 3).astype(np.float32)
    if marker_rgba is not None and len(marker_rgba) == len(pose):
        rgba = marker_rgba[sticks[seen, 0]] * np.array([0.8, 0.8, 0.8, 0.9], np.float32)
    else:
        rgba = np.tile(np.array(STICK, np.float32), (int(seen.sum()), 1))
    out.seen_rgba = np.repeat(rgba.astype(np.float32), 2, axis=0)
    idx = np.flatnonzero(filled)
    out.filled_sticks = [int(i) for i in idx]
    if not len(idx):
        return out
    out.filled = np.stack([a[idx], b[idx]], axis=1).reshape(-1, 3).astype(np.float32)
    candidate = (kind[sticks[idx, 0]] == CANDIDATE_FILL) | (kind[sticks[idx, 1]] == CANDIDATE_FILL)
    colours = np.where(candidate[:, None], np.array(CANDIDATE_RGBA), np.array(ACCEPTED_RGBA)).astype(np.float32)
    if medians is not None and len(medians) == len(sticks):
        dev = length_deviation(pose[None], sticks[idx], medians[idx])[0]
        bad = np.isfinite(dev) & (dev > tolerance)
        colours[bad] = BONE_BAD_RGBA
        out.red = [int(i) for i in idx[bad]]
    out.filled_rgba = np.repeat(colours, 2, axis=0)
    return out
