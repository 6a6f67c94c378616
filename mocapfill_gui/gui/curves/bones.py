"""The selected group's bones over time: how far its worst stick is off its median length.

A fill can follow each marker's curve smoothly and still stretch a forearm by 15 % in the
middle of the gap. Under the speed and acceleration, one strip shows, frame by frame, the
largest deviation in percent of any stick touching the selected markers from that pair's
median length in the take; the frames where that stick runs through a fill are drawn in the
fill's state colour, and a dashed red line marks the tolerance above which the 3-D view
draws the stick red. Outside the gap the strip shows what the recording itself allows.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.skeleton import stick_lengths
from mocapfill_gui.gui.curves.plots import add_curve_plot
from mocapfill_gui.gui.style import BONE_BAD, CURSOR, DATA_PEN, STATE_COLOURS
from mocapfill_gui.gui.view3d.bones import ACCEPTED_FILL, BONE_TOLERANCE, CANDIDATE_FILL, NO_FILL
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE

TITLE = "bones %"


def worst_deviation(
    positions: np.ndarray, kind: np.ndarray, sticks: np.ndarray, medians: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, the largest |length / median - 1| of ``sticks`` (NaN where none is drawn),
    and the fill kind of that stick's filled end (NO_FILL where it runs between seen markers)."""
    n = positions.shape[0]
    if len(sticks) == 0 or n == 0:
        return np.full(n, np.nan), np.zeros(n, np.int8)
    with np.errstate(invalid="ignore", divide="ignore"):
        dev = np.abs(stick_lengths(positions, sticks) / np.where(medians > 0, medians, np.nan) - 1.0)
    known = np.isfinite(dev)
    filled = np.where(known, dev, -1.0)
    worst = filled.argmax(axis=1)
    rows = np.arange(n)
    value = np.where(known.any(axis=1), filled[rows, worst], np.nan)
    a, b = sticks[worst, 0], sticks[worst, 1]
    end = np.maximum(kind[rows, a], kind[rows, b]).astype(np.int8)
    # a candidate end outweighs an accepted one: that stick is still to be judged
    end = np.where((kind[rows, a] == CANDIDATE_FILL) | (kind[rows, b] == CANDIDATE_FILL), CANDIDATE_FILL, end)
    return value, np.where(np.isfinite(value), end, NO_FILL).astype(np.int8)


class BoneStrip:
    """One thin plot under the motion strip of a ``CurvesPanel``."""

    def __init__(self, panel, row: int, link):
        self.panel = panel
        self.positions: np.ndarray | None = None
        self.kind: np.ndarray | None = None
        self.sticks = np.zeros((0, 2), np.int64)
        self.medians = np.zeros(0)
        self.markers: list[int] = []
        self.tolerance = BONE_TOLERANCE
        self.worst = np.zeros(0)  # the curve drawn: worst deviation per frame, a fraction
        p = self.plot = add_curve_plot(panel, row, TITLE, link)
        self.data = p.plot(pen=pg.mkPen(DATA_PEN, width=1.2), connect="finite")
        self.fills = {
            CANDIDATE_FILL: p.plot(pen=pg.mkPen(STATE_COLOURS[CANDIDATE], width=2.0), connect="finite"),
            ACCEPTED_FILL: p.plot(pen=pg.mkPen(STATE_COLOURS[ACCEPTED], width=2.0), connect="finite"),
        }
        self.limit = pg.InfiniteLine(
            100 * self.tolerance, angle=0, pen=pg.mkPen(BONE_BAD, width=1, style=QtCore.Qt.PenStyle.DashLine)
        )
        p.addItem(self.limit)
        self.cursor = pg.InfiniteLine(0, angle=90, pen=pg.mkPen(CURSOR, width=1))
        p.addItem(self.cursor)
        self.region = pg.LinearRegionItem(movable=False, brush=(255, 255, 255, 25), pen=pg.mkPen(None))
        self.region.hide()
        p.addItem(self.region)
        layout = panel.ci.layout
        layout.setRowStretchFactor(row, 3)
        p.setToolTip(
            "the selected markers' bones: how far the stick furthest from its median length in the take is "
            "off, in %, frame by frame (orange/green: through a fill; dashed red: the tolerance, View > Bone "
            "length tolerance)"
        )

    def set_take(self, positions: np.ndarray, kind: np.ndarray, sticks, medians: np.ndarray, first: int) -> None:
        """``positions`` with fills put in and ``kind`` their fill kinds (both updated in place as
        the review goes on); ``medians``: each stick's median length, in the same unit."""
        self.positions, self.kind = positions, kind
        self.sticks = np.asarray(sticks, dtype=np.int64).reshape(-1, 2)
        self.medians = np.asarray(medians, dtype=float)
        self.plot.getAxis("bottom").set_offset(first)
        self.markers = []
        self.clear()

    def clear(self) -> None:
        self.worst = np.zeros(0)
        self.data.setData([], [])
        for c in self.fills.values():
            c.setData([], [])
        self.region.hide()

    def set_tolerance(self, tolerance: float) -> None:
        self.tolerance = float(tolerance)
        self.limit.setValue(100 * self.tolerance)

    def show(self, markers: list[int]) -> None:
        """The sticks touching ``markers`` (the group under review)."""
        self.markers = [int(m) for m in markers]
        self.refresh()

    def show_gap(self, gap: Gap | None) -> None:
        if gap is None:
            self.region.hide()
        else:
            self.region.setRegion((gap.start - 0.5, gap.stop - 0.5))
            self.region.show()

    def group_sticks(self) -> np.ndarray:
        if not self.markers or not len(self.sticks):
            return np.zeros(0, np.int64)
        mine = np.isin(self.sticks, self.markers).any(axis=1)
        return np.flatnonzero(mine & (self.medians > 0))

    def refresh(self) -> None:
        idx = self.group_sticks()
        if self.positions is None or self.kind is None or not len(idx):
            self.clear()
            return
        worst, end = worst_deviation(self.positions, self.kind, self.sticks[idx], self.medians[idx])
        self.worst = worst
        frames = np.arange(len(worst), dtype=float)
        self.data.setData(frames, 100 * worst)
        for k, curve in self.fills.items():
            # a fill's stretch with its neighbour sample each side, so it joins the data line
            on = end == k
            near = on | np.r_[on[1:], False] | np.r_[False, on[:-1]]
            curve.setData(frames, np.where(near, 100 * worst, np.nan))

    def set_frame(self, frame: int) -> None:
        self.cursor.setValue(frame)
