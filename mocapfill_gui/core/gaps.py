"""Gaps as runs of missing samples, and frames grouped by their set of missing markers.

Indices are 0-based into the file's frames, ``stop`` exclusive, so a gap is a slice.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, order=True)
class Gap:
    """One run of missing samples of one marker; the unit a technician accepts or rejects."""

    marker: int
    start: int
    stop: int

    @property
    def frames(self) -> int:
        return self.stop - self.start

    @property
    def key(self) -> str:
        """Stable identifier used by the review session and its sidecar file."""
        return f"{self.marker}:{self.start}:{self.stop}"

    @classmethod
    def from_key(cls, key: str) -> Gap:
        m, a, b = (int(v) for v in key.split(":"))
        return cls(m, a, b)


@dataclass(frozen=True)
class Segment:
    """A run of consecutive frames that all miss exactly the same markers."""

    start: int
    stop: int
    missing: tuple[int, ...]


@dataclass
class GapReport:
    gaps: list[Gap]
    fully_missing: list[int]
    n_frames: int
    n_markers: int
    missing_fraction: float
    segments: list[Segment] = field(default_factory=list)

    @property
    def longest(self) -> Gap | None:
        return max(self.gaps, key=lambda g: g.frames, default=None)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of every run of True in a 1-D boolean array."""
    m = np.asarray(mask, dtype=bool)
    if m.size == 0:
        return []
    d = np.diff(np.concatenate(([0], m.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    stops = np.flatnonzero(d == -1)
    return list(zip(starts.tolist(), stops.tolist()))


def missing_mask(positions: np.ndarray) -> np.ndarray:
    """(frames, markers) True where a sample is missing (any coordinate NaN)."""
    return np.isnan(positions).any(axis=2)


def find_gaps(positions: np.ndarray) -> GapReport:
    """Gaps of every marker that is seen at least once; markers never seen are listed apart.

    A marker missing for the whole take has nothing to fill from, so it is not a gap.
    """
    return gaps_of_mask(missing_mask(positions))


def gaps_of_mask(miss: np.ndarray) -> GapReport:
    """``find_gaps`` of a (frames, markers) mask, True where a sample is missing."""
    n_frames, n_markers = miss.shape
    gaps: list[Gap] = []
    fully: list[int] = []
    for m in range(n_markers):
        col = miss[:, m]
        if n_frames and col.all():
            fully.append(m)
            continue
        gaps.extend(Gap(m, a, b) for a, b in runs(col))
    seen = [m for m in range(n_markers) if m not in set(fully)]
    frac = float(miss[:, seen].mean()) if seen and n_frames else 0.0
    return GapReport(gaps, fully, n_frames, n_markers, frac, segments(miss, exclude=fully))


def segments(miss: np.ndarray, exclude: list[int] | tuple[int, ...] = ()) -> list[Segment]:
    """Consecutive frames with the same set of missing markers (ignoring ``exclude``)."""
    n_frames, n_markers = miss.shape
    keep = np.ones(n_markers, dtype=bool)
    keep[list(exclude)] = False
    sub = miss[:, keep]
    idx = np.flatnonzero(keep)
    out: list[Segment] = []
    if n_frames == 0:
        return out
    change = np.flatnonzero((sub[1:] != sub[:-1]).any(axis=1)) + 1
    bounds = np.concatenate(([0], change, [n_frames]))
    for a, b in itertools.pairwise(bounds):
        missing = tuple(int(v) for v in idx[sub[a]])
        if missing:
            out.append(Segment(int(a), int(b), missing))
    return out
