"""What every fill method returns: a candidate with its provenance, or a stated refusal.

A method that cannot fill a gap says so (``Unfillable`` with a reason) instead of
returning garbage; the review session and the CLI show that reason to the technician.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from mocapfill_gui.core.gaps import Gap

Progress = Callable[[float, str], None]
"""progress(fraction in [0, 1], short message)."""

Cancel = Callable[[], bool]
"""cancel() -> True once the caller wants the fill stopped."""


class FillError(Exception):
    """This method cannot fill this gap; the message says why, in the technician's terms."""


class Cancelled(Exception):
    """The caller asked the fill to stop; nothing partial is returned."""


@dataclass
class NeighbourTrace:
    """Which database poses produced each filled frame, so the GUI can show them.

    Rows are the frames ``start .. start + len(weight)`` of the take.
    """

    start: int
    sources: list[str]
    take_index: np.ndarray  # (n, k) int32, index into ``sources``
    frame: np.ndarray  # (n, k) int32, frame within that source take
    weight: np.ndarray  # (n, k) float32, kernel-regression weights (rows sum to 1)
    poses: np.ndarray | None = None  # (n, k, M, 3) float32, placed in the take's coordinates


@dataclass
class GapFill:
    """A candidate fill for one gap."""

    gap: Gap
    values: np.ndarray  # (gap.frames, 3) in the take's units
    method: str
    params: dict[str, Any] = field(default_factory=dict)
    donors: tuple[str, ...] = ()
    quality: float | None = None  # estimated RMS error in the take's units; lower is better
    quality_basis: str = ""  # how ``quality`` was estimated, in words
    frame_cost: np.ndarray | None = None  # (gap.frames,) per-frame cost, where the method has one
    neighbours: NeighbourTrace | None = None
    group: str = ""  # shared by gaps that were filled together in one solve


@dataclass
class Unfillable:
    gap: Gap
    method: str
    reason: str


FillOutcome = GapFill | Unfillable


@dataclass
class FillContext:
    """The take as the engine sees it: no file handling, no Qt."""

    positions: np.ndarray  # (frames, markers, 3) float64, NaN where missing
    labels: list[str]  # canonical labels (after the last ':')
    rate: float
    name: str = ""
    source_path: str = ""
    units: str = ""  # "mm", "cm", "m" as the file says; "" when unknown

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_markers(self) -> int:
        return int(self.positions.shape[1])

    def index(self, label: str) -> int:
        try:
            return self.labels.index(label)
        except ValueError:
            raise FillError(f"no marker named {label!r} in this take") from None


@dataclass
class FillOptions:
    """Parameters of a fill request; defaults are the benchmarked ones."""

    method: str = "auto"
    donors: tuple[str, ...] | None = None  # user-chosen donor labels (pattern: 1, rigid: >= 3)
    max_gap_s: float | None = None  # leave longer gaps unfilled
    spline_support: int = 8  # frames of support wanted on each side of a spline fill
    # data-driven prior fill
    k: int = 32  # prior defaults measured leave-one-actor-out (see engine/prior_fill.py)
    w_pose: float = 1.0
    w_motion: float = 30.0
    w_smooth: float = 1000.0
    self_prior: bool = True  # let the take's own complete frames join the prior
    prior: Any = None  # a loaded database, or a list of paths (database file, C3D files, folders)
    extra: dict[str, Any] = field(default_factory=dict)
