"""Edits of recorded samples: the fixes a check proposes, applied to a take's arrays or to its file.

A fix never invents a sample. A swap exchanges two markers' recorded samples over a stretch; a
relabel moves a trajectory's samples under another marker's label (the source goes missing
there); a cut makes samples missing, so the fill machinery treats them as a gap. In the file a
moved sample keeps its bytes (coordinates, residual and camera mask as recorded) and a cut sample
is written missing (coordinates 0, residual -1).

Edits apply in order, each to the result of the ones before it, so "the samples labelled A after
the swaps" is what a later cut of A removes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from mocapfill_gui.core import c3d_format as fmt

MISSING = -1  # source of a sample that an edit made missing


class EditKind(StrEnum):
    SWAP = "swap"  # markers (a, b): their samples exchanged
    CUT = "cut"  # markers (m, ...): their samples made missing
    RELABEL = "relabel"  # markers (source, target): the source's samples become the target's


@dataclass(frozen=True)
class SampleEdit:
    """One edit over frames ``start:stop`` (0-based, stop exclusive)."""

    kind: EditKind
    start: int
    stop: int
    markers: tuple[int, ...]

    def check(self, n_frames: int, n_markers: int) -> None:
        """Raise ``ValueError`` saying why this edit does not fit a take of this size."""
        if not 0 <= self.start < self.stop <= n_frames:
            raise ValueError(f"{self.kind} over frames {self.start}..{self.stop} lies outside the take (0..{n_frames})")
        if not self.markers or any(not 0 <= m < n_markers for m in self.markers):
            raise ValueError(f"{self.kind} names a marker the take does not have ({list(self.markers)})")
        if self.kind in (EditKind.SWAP, EditKind.RELABEL) and (len(self.markers) != 2 or len(set(self.markers)) != 2):
            raise ValueError(f"a {self.kind} takes two different markers, not {list(self.markers)}")
        if self.kind == EditKind.CUT and len(set(self.markers)) != len(self.markers):
            raise ValueError(f"a cut names a marker twice ({list(self.markers)})")

    @property
    def frames(self) -> int:
        return self.stop - self.start

    def to_record(self) -> dict:
        return {"kind": str(self.kind), "start": self.start, "stop": self.stop, "markers": list(self.markers)}

    @classmethod
    def from_record(cls, rec) -> SampleEdit:
        """The edit a record describes; ``ValueError`` when it is not one."""
        if not isinstance(rec, dict):
            raise ValueError("an edit is not a record")
        try:
            kind = EditKind(rec["kind"])
            start, stop = int(rec["start"]), int(rec["stop"])
            markers = tuple(int(m) for m in rec["markers"])
        except (KeyError, TypeError, ValueError):
            raise ValueError("an edit's record is damaged") from None
        return cls(kind, start, stop, markers)


def touched_rows(edits: Sequence[SampleEdit]) -> np.ndarray:
    """The frames any of ``edits`` changes, sorted."""
    if not edits:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate([np.arange(e.start, e.stop) for e in edits]))


def sources(edits: Sequence[SampleEdit], n_frames: int, n_markers: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows, src): for each touched frame, which recorded marker's sample every marker holds after
    the edits (``MISSING`` where none); composed in order on the touched frames only."""
    for e in edits:
        e.check(n_frames, n_markers)
    rows = touched_rows(edits)
    src = np.tile(np.arange(n_markers, dtype=np.int64), (rows.size, 1))
    for e in edits:
        r = slice(int(np.searchsorted(rows, e.start)), int(np.searchsorted(rows, e.stop)))
        if e.kind == EditKind.SWAP:
            a, b = e.markers
            src[r, [a, b]] = src[r, [b, a]]
        elif e.kind == EditKind.CUT:
            src[r, list(e.markers)] = MISSING
        else:
            s, t = e.markers
            src[r, t] = src[r, s]
            src[r, s] = MISSING
    return rows, src


def apply_edits(
    positions: np.ndarray, residuals: np.ndarray, cameras: np.ndarray, edits: Sequence[SampleEdit]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of the three sample arrays with ``edits`` applied (the inputs are not changed)."""
    pos, res, cam = positions.copy(), residuals.copy(), cameras.copy()
    if not edits:
        return pos, res, cam
    n_frames, n_markers = positions.shape[:2]
    rows, src = sources(edits, n_frames, n_markers)
    gone = src == MISSING
    take_from = np.where(gone, 0, src)
    r = rows[:, None]
    pos[rows] = positions[r, take_from]
    res[rows] = residuals[r, take_from]
    cam[rows] = cameras[r, take_from]
    pos[rows] = np.where(gone[..., None], np.nan, pos[rows])
    res[rows] = np.where(gone, -1.0, res[rows])
    cam[rows] = np.where(gone, 0, cam[rows])
    return pos, res, cam


def edited_missing(missing: np.ndarray, edits: Sequence[SampleEdit]) -> np.ndarray:
    """The (frames, markers) missing mask after ``edits``, from the recorded one."""
    out = missing.copy()
    if not edits:
        return out
    rows, src = sources(edits, *missing.shape)
    gone = src == MISSING
    out[rows] = np.where(gone, True, missing[rows[:, None], np.where(gone, 0, src)])
    return out


def _missing_sample(lay: fmt.Layout) -> np.ndarray:
    """One missing sample as the file's 4 * word bytes: coordinates 0, residual -1."""
    if lay.is_float:
        return np.frombuffer(fmt.encode_float(np.array([0, 0, 0, -1], np.float32), lay.processor), np.uint8)
    return np.array([0, 0, 0, -1], dtype=fmt.int_dtype(lay.processor)).view(np.uint8)


def patch_edit_bytes(lay: fmt.Layout, data: bytearray, edits: Sequence[SampleEdit]) -> int:
    """Apply ``edits`` to the file's bytes ``data`` in place; returns the samples changed."""
    if not edits:
        return 0
    rows, src = sources(edits, lay.n_frames, lay.n_points)
    buf = np.frombuffer(data, dtype=np.uint8)
    width = 4 * lay.word
    lanes = np.arange(width)
    base = lay.data_offset + rows.astype(np.int64) * lay.frame_bytes  # (R,)
    recorded = buf[base[:, None, None] + (np.arange(lay.n_points) * width)[None, :, None] + lanes].copy()  # (R, M, w)
    changed = src != np.arange(lay.n_points)[None, :]
    r_i, m_i = np.nonzero(changed)
    new = recorded[r_i, np.where(src[r_i, m_i] == MISSING, 0, src[r_i, m_i])]
    new[src[r_i, m_i] == MISSING] = _missing_sample(lay)
    buf[(base[r_i] + m_i * width)[:, None] + lanes] = new
    return int(r_i.size)
