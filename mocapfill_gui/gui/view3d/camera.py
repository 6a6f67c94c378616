"""Where the 3-D camera looks: the whole actor when a take opens, the gap under review on request.

pyqtgraph's field of view is horizontal, so in a view taller than wide the vertical extent
decides the distance: ``fit_distance`` accounts for both.
"""

from __future__ import annotations

import warnings

import numpy as np
from PySide6 import QtGui

FRAME_MARGIN = 1.3  # framing a gap: the extent of its markers and their sticks' other ends times this
FRAME_MIN_MM = 1000.0  # ... and at least this much: a single marker is framed with its limb and the trunk
DISTANCE_MM = (300.0, 20000.0)


def fit_distance(view, extent_mm: float) -> float:
    """Camera distance at which ``extent_mm`` spans the smaller side of ``view``."""
    w, h = max(view.width(), 1), max(view.height(), 1)
    aspect = min(1.0, h / w) if w > 50 else 0.65
    return float(extent_mm / (2 * np.tan(np.radians(view.opts["fov"]) / 2) * aspect))


def centre_on_take(view, positions: np.ndarray, scale: float, grid) -> None:
    """Camera on the actor at a body-sized distance; floor grid under the whole take."""
    if positions.size == 0:
        return
    step = max(1, positions.shape[0] // 200)
    ok = np.isfinite(positions).all(axis=2).mean(axis=1)
    first_full = int(np.argmax(ok))
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        pts = (positions[::step] * scale).reshape(-1, 3)
        lo, hi = np.nanpercentile(pts, 2, axis=0), np.nanpercentile(pts, 98, axis=0)
        first = np.nanmedian(positions[first_full] * scale, axis=0)
    if not (np.isfinite(lo).all() and np.isfinite(first).all()):
        return
    height = float(hi[2] - lo[2]) if hi[2] > lo[2] else 1800.0
    view.opts["center"] = QtGui.QVector3D(float(first[0]), float(first[1]), float(lo[2] + 0.55 * height))
    view.setCameraPosition(distance=float(np.clip(fit_distance(view, 1.3 * height), 2000.0, DISTANCE_MM[1])))
    mid = (lo + hi) / 2
    size = float(max(hi[0] - lo[0], hi[1] - lo[1], 2000.0)) + 2000.0
    grid.resetTransform()
    grid.setSize(size, size)
    grid.translate(float(mid[0]), float(mid[1]), float(min(lo[2], 0.0)))


def frame_points(view, pts: np.ndarray, around: np.ndarray | None = None) -> bool:
    """Centre the camera on ``pts`` (n, 3) in mm and zoom so they and ``around`` (the body
    parts joined to them) fill the view with a margin."""
    pts = pts[np.isfinite(pts).all(axis=1)]
    if not len(pts):
        return False
    centre = pts.mean(axis=0)
    seen = pts if around is None else np.vstack([pts, around[np.isfinite(around).all(axis=1)]])
    extent = float(np.linalg.norm(seen.max(axis=0) - seen.min(axis=0)))
    extent = max(extent * FRAME_MARGIN, FRAME_MIN_MM)
    view.opts["center"] = QtGui.QVector3D(float(centre[0]), float(centre[1]), float(centre[2]))
    view.setCameraPosition(distance=float(np.clip(fit_distance(view, extent), *DISTANCE_MM)))
    return True
