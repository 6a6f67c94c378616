"""A body part's own root frame: poses seen from the visible segment the part hangs from.

Every pose is normalised to the pelvis (``normalise``). An arm hangs from the thorax, the head
from the neck, and in the pelvis frame their positions carry the spine's bend and twist too:
two frames with the same arm held the same way against the chest look far apart when the actor
bends over in one of them. Seen from the thorax they are near. So a part's search may place
every pose in the frame of its anchor markers (the visible markers most rigidly tied to it),
fitted rigidly onto one reference shape of those markers, the same for the database and the
take; its features are then positions (and velocities) in that frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mocapfill_gui.engine.rigid_fit import rigid_fit

REF_SAMPLE = 1000  # database poses averaged into the reference shape


@dataclass(frozen=True)
class PartFrame:
    """The anchor markers (database columns) a part's frame is fitted to, and their reference shape."""

    cols: tuple[int, ...]
    ref: np.ndarray = field(compare=False)  # (A, 3) mm, centred

    def key(self) -> tuple:
        return (self.cols, np.round(self.ref, 6).tobytes())


def reference(pose: np.ndarray) -> np.ndarray:
    """The mean shape (A, 3), centred, of anchor poses (n, A, 3) (NaN rows left out)."""
    ok = np.isfinite(pose).all(axis=(1, 2))
    mean = pose[ok].astype(np.float64).mean(axis=0) if ok.any() else np.zeros(pose.shape[1:])
    return mean - mean.mean(axis=0)


def fit(anchors: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (n, 3, 3) and origins (n, 3) of the frames of ``anchors`` (n, A, 3) fitted onto
    ``ref``: anchors ~ rot @ ref + origin. NaN where the anchors are not all seen."""
    ok = np.isfinite(anchors).all(axis=(1, 2))
    rot = np.full((len(anchors), 3, 3), np.nan)
    tr = np.full((len(anchors), 3), np.nan)
    if ok.any():
        rot[ok], tr[ok] = rigid_fit(ref, anchors[ok])
    return rot, tr


def apply(pose: np.ndarray, vel: np.ndarray | None, rot: np.ndarray, tr: np.ndarray):
    """``pose`` and ``vel`` (n, M, 3) seen from the frames (``fit``): rot' (x - origin)."""
    placed = (pose - tr[:, None]) @ rot  # as batched products: several times an einsum's speed
    return placed, (None if vel is None else vel @ rot)


def place(pose: np.ndarray, vel: np.ndarray | None, anchors: np.ndarray, ref: np.ndarray):
    """``pose`` (n, M, 3) and ``vel`` (n, M, 3) in the frame of ``anchors`` (n, A, 3) fitted onto
    ``ref``. Rows whose anchors are not all seen come out NaN."""
    return apply(pose, vel, *fit(anchors, ref))
