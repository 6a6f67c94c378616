"""One gap's share of the prior's energy: its pose and motion targets, offset and pose weight.

The kernel-regression mean of the neighbours is another body's pose: its markers sit a few
centimetres off this actor's. The offset (real minus estimate) is measured in the frames just
before and just after the gap and blended across it; next to real data the pose term fades
(``pose_taper``) so the fill leaves each border with the data's own position and velocity.
"""

from __future__ import annotations

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOptions
from mocapfill_gui.engine.prior import quality
from mocapfill_gui.engine.prior.estimate import Estimate, Prepared
from mocapfill_gui.engine.prior.synthesis import BORDER, Run, finite_run


def offsets(p: Prepared, est: Estimate, col: int, s: int, g: Gap, options: FillOptions) -> np.ndarray:
    """Actor offset (real minus estimate) before and after the gap, blended across it: (n + 2, 3)."""
    lo = int(est.frames[0])

    def side(a: int, b: int):
        a, b = max(a, lo), min(b, lo + len(est.frames))
        if b <= a:
            return None
        diff = p.local[a:b, col] - est.pose[a - lo : b - lo, s]
        ok = np.isfinite(diff).all(axis=1)
        return diff[ok].mean(axis=0) if ok.any() else None

    span = int(options.prior_tuning.offset_frames)
    before, after = side(g.start - span, g.start), side(g.stop, g.stop + span)
    n = g.frames
    if before is None and after is None:
        return np.zeros((n + 2, 3))
    if before is None or after is None:
        return np.repeat((before if after is None else after)[None], n + 2, axis=0)
    t = (np.arange(n + 2) / (n + 1.0))[:, None]
    return (1 - t) * before + t * after


def pose_taper(n: int, has_before: bool, has_after: bool, options: FillOptions) -> np.ndarray:
    """Per-frame pose weight, fading towards each known border.

    Next to real data the neighbour mean must yield to the data itself, so the fill leaves
    the border with the data's own position and velocity.
    """
    ramp = float(options.prior_tuning.taper_frames)
    if ramp <= 0:
        return np.full(n, options.w_pose)
    dist = quality.frames_to_data(n, has_before, has_after)
    return options.w_pose * np.clip(dist / ramp, 0.0, 1.0) ** 2


def gap_run(p: Prepared, est: Estimate, col: int, s: int, g: Gap, options: FillOptions) -> tuple[Run, np.ndarray]:
    """The quadratic energy of one gap (``synthesis.Run``) and the offsets (n, 3) applied to its targets."""
    lo = int(est.frames[0])
    offs = offsets(p, est, col, s, g, options)
    if not options.prior_tuning.offset:
        offs = np.zeros_like(offs)
    n = g.frames
    target = est.pose[g.start - lo : g.stop - lo, s] + offs[1:-1]
    ext = np.arange(g.start - 1, g.stop + 1) - lo
    inside = (ext >= 0) & (ext < len(est.frames))
    vel = np.full((n + 2, 3), np.nan)
    vel[inside] = est.vel[ext[inside], s]
    step = 0.5 * (vel[1:] + vel[:-1]) / p.rate + np.diff(offs, axis=0)  # wanted step into each frame
    before = finite_run(p.local[max(g.start - BORDER, 0) : g.start, col][::-1])[::-1]
    after = finite_run(p.local[g.stop : g.stop + BORDER, col])
    weights = pose_taper(n, len(before) > 0, len(after) > 0, options)
    sigma = float(options.prior_tuning.confidence)
    if sigma > 0:  # neighbours that disagree pull less; motion and smoothness take over
        weights = weights / (1.0 + (est.spread[g.start - lo : g.stop - lo, s] / sigma) ** 2)
    return Run(target, step, before, after, weights), offs[1:-1]
