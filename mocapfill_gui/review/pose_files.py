"""The review autosave's pose files: written atomically, and read back only when their gap is shown.

A pose block holds a solve's neighbour poses (16 KB per filled frame), so a restored review keeps
no block in memory: ``SavedPoses`` names one and reads it when the 3-D view asks.
"""

from __future__ import annotations

import logging
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mocapfill_gui.core.files import create_temp
from mocapfill_gui.engine.api import PoseBlock
from mocapfill_gui.review.candidates import read_pose_block

log = logging.getLogger(__name__)


def write_npz(path: Path, arrays: dict[str, np.ndarray], compress: bool = False) -> None:
    """Atomically; pose blocks uncompressed (float noise: 8 % smaller for 40x the time)."""
    fd, tmp = create_temp(path, suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            (np.savez_compressed if compress else np.savez)(f, **arrays)  # type: ignore[arg-type]
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@dataclass(frozen=True)
class SavedPoses:
    """A pose block of the autosave (``api.LazyPoses``), read each time its gap is shown; checked
    when the review was restored, so a file gone or damaged since only costs the view its poses."""

    path: Path
    key: str
    start: int
    shape: tuple[int, ...]  # (n, k, markers, 3)
    n_frames: int
    n_markers: int

    def __call__(self) -> PoseBlock:
        try:
            start, poses = read_pose_block(self.path, self.n_frames, self.n_markers)
            if start == self.start and poses.shape == self.shape:
                return PoseBlock(start, poses, self.key)
            log.warning("%s: the pose block changed since the review was restored; poses not shown", self.path)
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
            log.warning("%s: neighbour poses not read (%s)", self.path, e)
        return PoseBlock(self.start, np.full(self.shape, np.nan, np.float32), self.key)
