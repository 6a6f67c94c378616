"""x, y, z of the selected marker, with its fills overlaid so the joins can be judged.

Each fill is drawn together with the last real sample before and the first after the gap,
so a jump or a kink at the border shows as one. Lengths are in millimetres whatever the
file's unit (a take in metres reads as one in mm), with plain axis titles (no "x0.001"
scale that pyqtgraph would add). Under speed and acceleration, the selected group's bones:
how far the worst stick is off its median length, over time (``bones``).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.curves.bones import BoneStrip
from mocapfill_gui.gui.curves.evidence import LocalTests
from mocapfill_gui.gui.curves.motion import MotionStrip
from mocapfill_gui.gui.curves.other import OtherCandidates
from mocapfill_gui.gui.curves.plots import add_curve_plot
from mocapfill_gui.gui.style import AXIS_COLOURS, CURSOR, PLOT_BACKGROUND, STATE_COLOURS
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, ReviewSession

COMPACT_PLOT_PX = 64  # a plot shorter than this drops its axis title
AXES = ("x", "y", "z")


def _joined(
    positions: np.ndarray, marker: int, gaps: list[Gap], values: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Frames and (n, 3) values of several fills, each with its border samples, NaN between."""
    xs, ys = [], []
    F = positions.shape[0]
    for g, v in zip(gaps, values):
        a, b = max(g.start - 1, 0), min(g.stop + 1, F)
        seg = positions[a:b, marker].copy()
        seg[g.start - a : g.start - a + g.frames] = v
        xs.append(np.arange(a, b, dtype=float))
        ys.append(seg)
        xs.append(np.array([np.nan]))
        ys.append(np.full((1, 3), np.nan))
    if not xs:
        return np.zeros(0), np.zeros((0, 3))
    return np.concatenate(xs), np.concatenate(ys)


def curve_range(gap: Gap, n_frames: int) -> tuple[float, float]:
    """Frames to show around a gap: the gap with real data each side to judge the joins,
    never far past either end of the take (a 2,600-frame gap in a 2,750-frame take)."""
    margin = max(60, gap.frames // 2)
    lo, hi = gap.start - margin, gap.stop + margin
    last = max(n_frames - 1, 1)
    if hi > last:  # shift the margin that would fall off one end to the other
        lo -= hi - last
        hi = last
    if lo < 0:
        hi = min(hi - lo, last)
        lo = 0
    return float(lo), float(hi)


class CurvesPanel(pg.GraphicsLayoutWidget):
    seek_requested = QtCore.Signal(int)

    def __init__(self, parent=None):
        # before the widget exists: it is resized (and titles fitted) while it is being built
        self.full_title = ""  # the title line in full (it is elided to the pane's width)
        self.units_note = ""  # the units, on the title line while the axis titles are too short for them
        self.axis_titles: dict[pg.AxisItem, str] = {}  # each left axis's title in full, units and all
        super().__init__(parent)
        self.setBackground(PLOT_BACKGROUND)
        self.positions: np.ndarray | None = None
        self.session: ReviewSession | None = None
        self.marker: int | None = None
        self.gap: Gap | None = None
        self.to_mm = 1.0
        self.plots: list[pg.PlotItem] = []
        self.data: list[pg.PlotDataItem] = []  # x, y, z of the marker (fills left out)
        self.cands: list[pg.PlotDataItem] = []
        self.accepted: list[pg.PlotDataItem] = []
        self.cursors: list[pg.InfiniteLine] = []
        for i, (name, colour) in enumerate(zip(AXES, AXIS_COLOURS)):
            p = add_curve_plot(self, i, name, self.plots[0] if i else None)
            if i < 2:
                p.getAxis("bottom").setStyle(showValues=False)
            self.data.append(p.plot(pen=pg.mkPen(colour, width=1.5), connect="finite"))
            self.accepted.append(p.plot(pen=pg.mkPen(STATE_COLOURS[ACCEPTED], width=2.5), connect="finite"))
            self.cands.append(p.plot(pen=pg.mkPen(STATE_COLOURS[CANDIDATE], width=2.5), connect="finite"))
            cursor = pg.InfiniteLine(0, angle=90, pen=pg.mkPen(CURSOR, width=1))
            p.addItem(cursor)
            self.cursors.append(cursor)
            self.plots.append(p)
        self.region = pg.LinearRegionItem(movable=False, brush=(255, 255, 255, 25), pen=pg.mkPen(None))
        self.region.hide()
        self.plots[0].addItem(self.region)
        self.title = self.plots[0].setTitle("no marker selected", color=(200, 200, 200), size="9pt")
        self.other = OtherCandidates(self.plots)  # the gap's other candidate (B), dashed
        self.motion = MotionStrip(self, first_row=len(AXES), link=self.plots[0])  # speed, acceleration
        self.bones = BoneStrip(self, row=len(AXES) + 2, link=self.plots[0])  # the group's worst bone length
        self.tests = LocalTests(self.ci, len(AXES) + 3, self.plots)  # the selected fill's local tests, on request
        for p in self.plots:
            p.scene().sigMouseClicked.connect(self._clicked)

    def set_take(self, positions: np.ndarray, session: ReviewSession, units: str = "", to_mm: float = 1.0) -> None:
        """``positions`` in the take's ``units``; ``to_mm`` turns them into the millimetres shown."""
        self.positions, self.session = positions, session
        self.to_mm = float(to_mm)
        for p, name in zip(self.plots, AXES):
            p.setLabel("left", f"{name} (mm)")
            self.axis_titles.pop(p.getAxis("left"), None)  # the new take's units
            p.getAxis("bottom").set_offset(session.first_frame)
        self._fit_labels()
        self.marker = self.gap = None
        self.motion.set_take(session, to_mm)
        self.other.clear()
        self.tests.refresh(positions, None, None, self.to_mm)
        for items in (self.data, self.cands, self.accepted):
            for c in items:
                c.setData([], [])
        self.full_title = ""  # nothing of the previous take comes back on a resize
        self.plots[0].setTitle("no marker selected")
        self.region.hide()
        self.plots[0].setXRange(0, max(positions.shape[0] - 1, 1), padding=0)

    def show_gap(self, gap: Gap | None) -> None:
        self.gap = gap
        if gap is None:
            return
        self.marker = gap.marker
        self.refresh()
        self._show_range()
        self.region.setRegion((gap.start - 0.5, gap.stop - 0.5))
        self.region.show()
        self.motion.show_gap(gap)
        self.bones.show_gap(gap)

    def refresh(self) -> None:
        if self.positions is None or self.marker is None or self.session is None:
            return
        m = self.marker
        frames = np.arange(self.positions.shape[0], dtype=float)
        gaps = [g for g in self.session.gaps if g.marker == m]
        by_state: dict[str, list[tuple[Gap, np.ndarray]]] = {CANDIDATE: [], ACCEPTED: []}
        for g in gaps:
            e = self.session.entry(g)
            if e.candidate is not None and e.state in by_state:
                by_state[e.state].append((g, e.candidate.values))
        cands, accepted = by_state[CANDIDATE], by_state[ACCEPTED]
        cx, cy = _joined(self.positions, m, [g for g, _ in cands], [v for _, v in cands])
        ax, ay = _joined(self.positions, m, [g for g, _ in accepted], [v for _, v in accepted])
        mm = self.to_mm
        for i in range(3):
            self.data[i].setData(frames, self.positions[:, m, i] * mm)
            self.cands[i].setData(cx, cy[:, i] * mm if len(cy) else cy)
            self.accepted[i].setData(ax, ay[:, i] * mm if len(ay) else ay)
        self.other.refresh(self.positions, m, self.session, mm)
        selected = self.gap if self.gap is not None and self.gap.marker == m else None
        fill = self.session.entry(selected).candidate if selected is not None else None
        before = self.tests.frames
        self.tests.refresh(self.positions, selected, fill, self.to_mm, self.session.first_frame)
        if self.tests.frames is not None and self.tests.frames != before:  # new tests (a fill came): in view
            self._show_range()
        self.motion.refresh(self.positions, m, self.session)
        label = self.session.labels[m]
        sel = ""
        if self.gap is not None and self.gap.marker == m:
            e = self.session.entry(self.gap)
            what: str = e.state
            if e.candidate is not None and e.state != REJECTED:
                c, q = e.candidate, ""
                if c.error_range is not None:  # the words of the table and the candidate box: the range
                    q = f", error {c.error_range.marker.short(self.to_mm)} mm"
                elif c.quality is not None:
                    q = f", est. error {c.quality * self.to_mm:.1f} mm"
                what += f", {e.candidate.method}{q}"
            sel = f" - gap {self.session.frames_text(self.gap)} ({what})"
        self.full_title = f"{label}{sel}"
        self._show_title()

    def show_tests(self, on: bool) -> None:
        """Overlay the selected fill's local tests (and widen the view to them), or take them away."""
        self.tests.on = bool(on)
        self.refresh()
        if self.gap is not None and self.positions is not None:
            self._show_range()

    def _show_range(self) -> None:
        if self.gap is None or self.positions is None:
            return
        lo, hi = self.tests.view_range(*curve_range(self.gap, self.positions.shape[0]))
        self.plots[0].setXRange(max(lo, 0), min(hi, self.positions.shape[0] - 1), padding=0)

    def resizeEvent(self, ev) -> None:
        super().resizeEvent(ev)
        self._fit_labels()
        if hasattr(self, "tests"):
            self.tests.fit_key()
        self._show_title()

    def _show_title(self) -> None:
        """The title line, with the units where the axis titles are short and there is room;
        elided to the pane's width (whole in its tooltip), never cut at the edge."""
        text = self.full_title
        if not text:
            return
        font = QtGui.QFont()
        font.setPointSizeF(9.0)
        vb = self.plots[0].getViewBox().width()  # the title sits over the plot, right of the axis
        fm, room = QtGui.QFontMetrics(font), max(int(vb) - 6 if vb > 50 else self.width() - 90, 60)
        with_units = text + self.units_note
        shown = with_units if fm.horizontalAdvance(with_units) <= room else text
        shown = fm.elidedText(shown, QtCore.Qt.TextElideMode.ElideRight, room)
        self.plots[0].setTitle(shown)
        self.setToolTip(with_units if shown != with_units else "")

    def _fit_labels(self) -> None:
        """Rotated axis titles need a plot's height; in a short pane they shrink to the name
        ("x", "|v|") and the units go to the title line, so titles never print over each other."""
        if not hasattr(self, "motion"):
            return  # still being built
        plots = [*self.plots, *self.motion.plots, self.bones.plot]
        roomy = self.height() / max(len(plots), 1) >= COMPACT_PLOT_PX
        for p in plots:
            axis = p.getAxis("left")
            full = self.axis_titles.get(axis) or axis.labelText
            self.axis_titles[axis] = full
            axis.setLabel(full if roomy else full.split(" ")[0])
        first = self.axis_titles.get(self.plots[0].getAxis("left"), "")
        unit = first.partition("(")[2].rstrip(")") or "mm"
        self.units_note = "" if roomy else f"  (x y z {unit}, |v| m/s, |a| m/s², bones % off)"

    def set_frame(self, frame: int) -> None:
        for c in self.cursors:
            c.setValue(frame)
        self.motion.set_frame(frame)
        self.bones.set_frame(frame)

    def _clicked(self, ev) -> None:
        if ev.button() != QtCore.Qt.MouseButton.LeftButton or self.positions is None:
            return
        for p in self.plots:
            vb = p.getViewBox()
            if vb.sceneBoundingRect().contains(ev.scenePos()):
                self.seek_requested.emit(int(round(vb.mapSceneToView(ev.scenePos()).x())))
                return
