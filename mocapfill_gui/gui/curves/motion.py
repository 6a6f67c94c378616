"""Speed and acceleration of the selected marker under its x/y/z curves, to judge the joins.

A fill can meet the data at the right place yet with the wrong velocity: x, y and z then show
a faint kink, the speed a step and the acceleration a spike. Both are drawn for the whole
track with the fills put in (central differences, in m/s and m/s^2 whatever the take's unit),
the stretches that are fills in their state's colour, the gap's other candidate (B) in violet.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.curves.plots import add_curve_plot
from mocapfill_gui.gui.style import CURSOR, DATA_PEN, OTHER_COLOUR, STATE_COLOURS
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, ReviewSession


def speed_and_acceleration(track: np.ndarray, rate: float, to_m: float) -> tuple[np.ndarray, np.ndarray]:
    """|v| and |a| of an (F, 3) track (NaN where a neighbour sample is missing), in m/s and m/s^2."""
    n = len(track)
    v = np.full(n, np.nan)
    a = np.full(n, np.nan)
    if n >= 3:
        d = (track[2:] - track[:-2]) * (0.5 * rate * to_m)
        v[1:-1] = np.linalg.norm(d, axis=1)
        dd = (track[2:] - 2 * track[1:-1] + track[:-2]) * (rate * rate * to_m)
        a[1:-1] = np.linalg.norm(dd, axis=1)
    return v, a


def _spans(track: np.ndarray, pieces: list[tuple[Gap, np.ndarray]], rate: float, to_m: float):
    """Frames and (speed, acceleration) over each fill with a sample of data each side, NaN between."""
    xs: list[np.ndarray] = []
    vs: list[np.ndarray] = []
    acc: list[np.ndarray] = []
    nan = np.array([np.nan])
    F = len(track)
    for g, vals in pieces:
        a, b = max(g.start - 2, 0), min(g.stop + 2, F)
        seg = track[a:b].copy()
        seg[g.start - a : g.start - a + g.frames] = vals
        v, ac = speed_and_acceleration(seg, rate, to_m)
        xs += [np.arange(a, b, dtype=float), nan]
        vs += [v, nan]
        acc += [ac, nan]
    if not xs:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    return np.concatenate(xs), np.concatenate(vs), np.concatenate(acc)


class MotionStrip:
    """Two thin plots (speed, acceleration) added under the x/y/z plots of a ``CurvesPanel``."""

    def __init__(self, panel, first_row: int, link):
        self.panel = panel
        self.rate = 100.0
        self.to_m = 0.001
        self.plots: list[pg.PlotItem] = []
        self.data, self.cands, self.accepted, self.others, self.cursors, self.regions = [], [], [], [], [], []
        for i, name in enumerate(("|v| m/s", "|a| m/s²")):
            p = add_curve_plot(panel, first_row + i, name, link)
            self.data.append(p.plot(pen=pg.mkPen(DATA_PEN, width=1.2), connect="finite"))
            self.accepted.append(p.plot(pen=pg.mkPen(STATE_COLOURS[ACCEPTED], width=2.0), connect="finite"))
            self.cands.append(p.plot(pen=pg.mkPen(STATE_COLOURS[CANDIDATE], width=2.0), connect="finite"))
            self.others.append(
                p.plot(pen=pg.mkPen(OTHER_COLOUR, width=1.5, style=QtCore.Qt.PenStyle.DashLine), connect="finite")
            )
            cursor = pg.InfiniteLine(0, angle=90, pen=pg.mkPen(CURSOR, width=1))
            p.addItem(cursor)
            self.cursors.append(cursor)
            region = pg.LinearRegionItem(movable=False, brush=(255, 255, 255, 25), pen=pg.mkPen(None))
            region.hide()
            p.addItem(region)
            self.regions.append(region)
            self.plots.append(p)
        # the frame numbers under the last plot only (the bone strip's, below these)
        for p in [*panel.plots, *self.plots]:
            p.getAxis("bottom").setStyle(showValues=False)
        layout = panel.ci.layout
        for r in range(first_row):
            layout.setRowStretchFactor(r, 4)
        for r in range(first_row, first_row + 2):
            layout.setRowStretchFactor(r, 3)
        panel.scene().sigMouseClicked.connect(self._clicked)

    def set_take(self, session: ReviewSession, to_mm: float) -> None:
        self.rate = float(session.rate) if session.rate > 0 else 100.0
        self.to_m = float(to_mm) / 1000.0
        for p in self.plots:
            p.getAxis("bottom").set_offset(session.first_frame)
        self.clear()

    def clear(self) -> None:
        for items in (self.data, self.cands, self.accepted, self.others):
            for c in items:
                c.setData([], [])
        for r in self.regions:
            r.hide()

    def show_gap(self, gap: Gap | None) -> None:
        for r in self.regions:
            if gap is None:
                r.hide()
            else:
                r.setRegion((gap.start - 0.5, gap.stop - 0.5))
                r.show()

    def refresh(self, positions: np.ndarray, marker: int, session: ReviewSession) -> None:
        track = positions[:, marker]
        v, a = speed_and_acceleration(track, self.rate, self.to_m)
        frames = np.arange(len(track), dtype=float)
        by_state: dict[str, list[tuple[Gap, np.ndarray]]] = {CANDIDATE: [], ACCEPTED: []}
        others: list[tuple[Gap, np.ndarray]] = []
        for g in session.gaps:
            if g.marker != marker:
                continue
            e = session.entry(g)
            if e.candidate is not None and e.state in by_state:
                by_state[e.state].append((g, e.candidate.values))
            if e.previous is not None and e.candidate is not None:
                others.append((g, e.previous.values))
        for i, series in enumerate((v, a)):
            self.data[i].setData(frames, series)
        for items, pieces in (
            (self.cands, by_state[CANDIDATE]),
            (self.accepted, by_state[ACCEPTED]),
            (self.others, others),
        ):
            x, sv, sa = _spans(track, pieces, self.rate, self.to_m)
            items[0].setData(x, sv)
            items[1].setData(x, sa)

    def set_frame(self, frame: int) -> None:
        for c in self.cursors:
            c.setValue(frame)

    def _clicked(self, ev) -> None:
        if ev.button() != QtCore.Qt.MouseButton.LeftButton or self.panel.positions is None:
            return
        for p in self.plots:
            vb = p.getViewBox()
            if vb.sceneBoundingRect().contains(ev.scenePos()):
                self.panel.seek_requested.emit(int(round(vb.mapSceneToView(ev.scenePos()).x())))
                return
