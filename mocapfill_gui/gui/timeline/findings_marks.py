"""The check's findings on the timeline, and frames of markers picked there for a hand cut.

Each finding is an outline over its frames on the rows of its markers (a swap's two, a spike's
one, a fragment's marker and its unlabelled trajectory) in the findings' colour, with its kind's
glyph at its first frame; the outline's line says its state (dashed waiting, solid accepted,
dotted rejected). A Ctrl+drag across rows and frames picks a stretch: the markers whose rows it
crosses, over the frames it spans, drawn as a white box until it is cut or dropped.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui.style import FINDING_COLOUR, FINDING_GLYPHS, STRETCH_COLOUR
from mocapfill_gui.gui.timeline.gap_timeline import ROW_HALF, rect_path
from mocapfill_gui.review.states import ACCEPTED, CANDIDATE, REJECTED

LINE_STYLES = {
    CANDIDATE: QtCore.Qt.PenStyle.DashLine,
    ACCEPTED: QtCore.Qt.PenStyle.SolidLine,
    REJECTED: QtCore.Qt.PenStyle.DotLine,
}


class FindingMarks(QtCore.QObject):
    stretch_picked = QtCore.Signal(object, int, int)  # markers, start, stop (0-based, stop exclusive)
    finding_clicked = QtCore.Signal(str)  # key

    def __init__(self, timeline):
        super().__init__(timeline)
        self.timeline = timeline
        vb = timeline.getPlotItem().getViewBox()
        self.outlines: dict[str, QtWidgets.QGraphicsPathItem] = {}
        for z, (state, style) in enumerate(LINE_STYLES.items()):
            item = QtWidgets.QGraphicsPathItem()
            pen = QtGui.QPen(QtGui.QColor(*FINDING_COLOUR))
            pen.setCosmetic(True)
            pen.setWidth(2)
            pen.setStyle(style)
            item.setPen(pen)
            item.setZValue(26 + z)
            vb.addItem(item)
            self.outlines[state] = item
        self.glyphs = pg.ScatterPlotItem(pxMode=True, size=11, pen=pg.mkPen((20, 20, 25)), hoverable=True)
        self.glyphs.setZValue(35)
        self.glyphs.sigClicked.connect(self._glyph_clicked)
        vb.addItem(self.glyphs)
        self.current = QtWidgets.QGraphicsRectItem()  # the finding under review
        pen = QtGui.QPen(QtGui.QColor(*FINDING_COLOUR).lighter(140))
        pen.setCosmetic(True)
        pen.setWidth(3)
        self.current.setPen(pen)
        self.current.setZValue(31)
        self.current.hide()
        vb.addItem(self.current)
        self.box = QtWidgets.QGraphicsRectItem()  # a stretch being picked for a hand cut
        pen = QtGui.QPen(QtGui.QColor(*STRETCH_COLOUR))
        pen.setCosmetic(True)
        pen.setStyle(QtCore.Qt.PenStyle.DashDotLine)
        self.box.setPen(pen)
        self.box.setBrush(QtGui.QBrush(QtGui.QColor(*STRETCH_COLOUR, 40)))
        self.box.setZValue(32)
        self.box.hide()
        vb.addItem(self.box)
        self.stretch: tuple[list[int], int, int] | None = None
        self._drag_from: QtCore.QPointF | None = None
        self.session = None
        vb.drag_hook = self._drag

    # -- findings --------------------------------------------------------------------------
    def set_session(self, session) -> None:
        self.session = session
        self.clear_stretch()
        self.redraw()

    def redraw(self) -> None:
        s, tl = self.session, self.timeline
        spots: list[dict] = []
        rects: dict[str, tuple[list[float], list[float], list[int]]] = {state: ([], [], []) for state in LINE_STYLES}
        if s is not None:
            for key, e in s.findings.entries.items():
                f = e.finding
                rows = [tl.row_of(m) for m in f.markers]
                rows = [r for r in rows if r >= 0]
                if not rows:
                    continue
                starts, stops, rs = rects[e.state]
                for r in rows:
                    starts.append(f.start - 0.5)
                    stops.append(f.stop - 0.5)
                    rs.append(r)
                symbol = FINDING_GLYPHS[f.kind][0]
                spots.append({"pos": (f.start, min(rows)), "symbol": symbol, "data": key,
                              "brush": pg.mkBrush(*FINDING_COLOUR)})  # fmt: skip
        for state, (starts, stops, rs) in rects.items():
            self.outlines[state].setPath(rect_path(np.array(starts), np.array(stops), np.array(rs, dtype=float)))
        self.glyphs.setData(spots)

    def drawn(self) -> dict[str, list[str]]:
        """Keys of the findings drawn, per state (for tests)."""
        s = self.session
        out: dict[str, list[str]] = {state: [] for state in LINE_STYLES}
        if s is not None:
            for key, e in s.findings.entries.items():
                if any(self.timeline.row_of(m) >= 0 for m in e.finding.markers):
                    out[e.state].append(key)
        return out

    def show(self, key: str | None) -> None:
        """Outline the finding under review more strongly (None: none)."""
        s = self.session
        if key is None or s is None or key not in s.findings:
            self.current.hide()
            return
        f = s.findings.entry(key).finding
        rows = [self.timeline.row_of(m) for m in f.markers]
        rows = [r for r in rows if r >= 0]
        if not rows:
            self.current.hide()
            return
        lo, hi = min(rows) - ROW_HALF - 0.12, max(rows) + ROW_HALF + 0.12
        self.current.setRect(QtCore.QRectF(f.start - 0.5, lo, f.frames, hi - lo))
        self.current.show()

    def _glyph_clicked(self, _item, points, *_args) -> None:
        if len(points):
            self.finding_clicked.emit(str(points[0].data()))

    # -- a stretch for a hand cut ----------------------------------------------------------
    def _drag(self, ev) -> bool:
        tl = self.timeline
        if ev.button() != QtCore.Qt.MouseButton.LeftButton or tl.session is None:
            return False
        vb = tl.getPlotItem().getViewBox()
        p = vb.mapSceneToView(ev.scenePos())
        if ev.isStart():
            self._drag_from = vb.mapSceneToView(ev.buttonDownScenePos())
        if self._drag_from is None:
            return True
        a = self._drag_from
        start = int(np.floor(min(a.x(), p.x()) + 0.5))
        stop = int(np.floor(max(a.x(), p.x()) + 0.5)) + 1
        start, stop = max(0, start), min(tl.n_frames, stop)
        r0, r1 = int(round(min(a.y(), p.y()))), int(round(max(a.y(), p.y())))
        rows = [r for r in range(max(r0, 0), min(r1, len(tl.row_labels) - 1) + 1)]
        markers = [tl.marker_in_row(r) for r in rows]
        if rows and stop > start:
            self.box.setRect(
                QtCore.QRectF(start - 0.5, rows[0] - ROW_HALF, stop - start, rows[-1] - rows[0] + 2 * ROW_HALF)
            )
            self.box.show()
            self.stretch = (markers, start, stop)
        if ev.isFinish():
            self._drag_from = None
            if self.stretch is not None:
                self.stretch_picked.emit(*self.stretch)
        return True

    def clear_stretch(self) -> None:
        self.stretch = None
        self.box.hide()
