"""Where the 3-D view draws a point on screen, and which marker is under the cursor.

The GL scene is drawn with the widget's own projection and view matrices; applying them to
the markers in numpy gives their pixel positions, so hover and click need no GL picking
(which the core profile of software Mesa does not offer).
"""

from __future__ import annotations

import numpy as np

PICK_PX = 12.0  # a marker this close to the cursor is the one meant


def project(view, points: np.ndarray) -> np.ndarray:
    """(n, 2) widget pixel positions of (n, 3) scene points; NaN for points behind the camera."""
    w, h = max(view.width(), 1), max(view.height(), 1)
    region = viewport = (0, 0, w, h)
    mvp = view.projectionMatrix(region, viewport) * view.viewMatrix()
    m = np.array(mvp.data(), dtype=np.float64).reshape(4, 4).T  # Qt stores column-major
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    clip = np.c_[pts, np.ones(len(pts))] @ m.T
    out = np.full((len(pts), 2), np.nan)
    front = clip[:, 3] > 1e-9
    ndc = clip[front, :2] / clip[front, 3:4]
    out[front, 0] = (ndc[:, 0] + 1.0) * 0.5 * w
    out[front, 1] = (1.0 - ndc[:, 1]) * 0.5 * h
    return out


def nearest(screen: np.ndarray, x: float, y: float, limit: float = PICK_PX) -> int | None:
    """Index of the screen point nearest (x, y) within ``limit`` pixels, else None."""
    if not len(screen):
        return None
    d = np.hypot(screen[:, 0] - x, screen[:, 1] - y)
    d[~np.isfinite(d)] = np.inf
    i = int(np.argmin(d))
    return i if d[i] <= limit else None
