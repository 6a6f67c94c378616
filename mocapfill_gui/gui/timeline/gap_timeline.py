"""Marker timeline: one row per marker, gaps as rectangles coloured by review state.

Gaps are drawn as one QPainterPath per state, built in one vectorised call
(``pg.arrayToQPath``), so 100 markers x 100,000 frames with tens of thousands of gaps is a
handful of items, never one item per gap or per sample. Hit-testing (click, hover) is a
``searchsorted`` in the selected row.
"""

from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.frame_axis import FrameAxis
from mocapfill_gui.gui.style import CURSOR, LABEL_COLOUR, NO_DATA_COLOUR, PLOT_BACKGROUND, STATE_COLOURS, subject_colour
from mocapfill_gui.review.session import STATES, ReviewSession, State

STATE_NAMES = {
    State.UNFILLED: "unfilled",
    State.CANDIDATE: "candidate fill",
    State.ACCEPTED: "accepted",
    State.REJECTED: "rejected",
}
ROW_HALF = 0.38
LABEL_POINTS = 7.5  # the smallest label size; rows with more room get larger labels, up to LABEL_MAX_POINTS
LABEL_MAX_POINTS = 9.5


def rect_path(start: np.ndarray, stop: np.ndarray, row: np.ndarray) -> QtGui.QPainterPath:
    """One path holding a closed rectangle per gap: x from start to stop, y = row +- ROW_HALF."""
    n = len(start)
    if n == 0:
        return QtGui.QPainterPath()
    x0, x1 = start.astype(float), stop.astype(float)
    y0, y1 = row - ROW_HALF, row + ROW_HALF
    x = np.stack([x0, x1, x1, x0, x0], axis=1).ravel()
    y = np.stack([y0, y0, y1, y1, y0], axis=1).ravel()
    connect = np.tile(np.array([1, 1, 1, 1, 0], dtype=np.int32), n)
    return pg.arrayToQPath(x, y, connect=connect)


class TimeViewBox(pg.ViewBox):
    """Wheel zooms time only; Shift+wheel scrolls the marker rows; Ctrl+wheel zooms the rows;
    a Ctrl+drag goes to ``drag_hook`` (it picks frames of markers), other drags pan."""

    drag_hook = None  # callable(ev) -> bool: True when it took the drag

    def mouseDragEvent(self, ev, axis=None):
        if (
            self.drag_hook is not None
            and ev.modifiers() & QtCore.Qt.KeyboardModifier.ControlModifier
            and self.drag_hook(ev)
        ):
            ev.accept()
            return
        super().mouseDragEvent(ev, axis)

    def wheelEvent(self, ev, axis=None):
        mods = ev.modifiers()
        if mods & QtCore.Qt.KeyboardModifier.ShiftModifier:
            (_, _), (y0, y1) = self.viewRange()
            step = -np.sign(ev.delta()) * max(1.0, 0.1 * (y1 - y0))
            self.translateBy(y=step)
            ev.accept()
            return
        super().wheelEvent(ev, axis=1 if mods & QtCore.Qt.KeyboardModifier.ControlModifier else 0)


class GapTimeline(pg.PlotWidget):
    gap_clicked = QtCore.Signal(object)  # Gap
    seek_requested = QtCore.Signal(int)

    def __init__(self, parent=None):
        self.frame_axis = FrameAxis("bottom")
        super().__init__(
            parent, background=PLOT_BACKGROUND, viewBox=TimeViewBox(), axisItems={"bottom": self.frame_axis}
        )
        self.session: ReviewSession | None = None
        self.labels: list[str] = []  # every marker's label, by marker index
        self.row_labels: list[str] = []  # the rows shown, top to bottom
        self.subjects: list[str] = []
        self.subject_filter: str | None = None  # show only this subject's rows
        self._row_of = np.zeros(0, np.int64)  # marker -> row shown (-1: filtered out)
        self._marker_at = np.zeros(0, np.int64)  # row -> marker
        self._bands: list[QtWidgets.QGraphicsRectItem] = []
        self.rate = 100.0
        self.n_frames = 0
        self.draw_seconds = 0.0  # time of the last full rebuild of the gap shapes
        self.hover_text = ""
        self._starts = np.zeros(0, np.int64)
        self._stops = np.zeros(0, np.int64)
        self._rows = np.zeros(0, np.int64)
        self._state = np.zeros(0, np.int8)
        self._by_row: dict[int, np.ndarray] = {}
        self._index: dict[Gap, int] = {}
        pi = self.getPlotItem()
        pi.setMenuEnabled(False)
        pi.hideButtons()
        pi.showGrid(x=True, y=False, alpha=0.15)
        pi.setLabel("bottom", "frame (the file's numbers)")
        font = QtGui.QFont()
        font.setPointSizeF(LABEL_POINTS)
        pi.getAxis("left").setStyle(tickFont=font)
        pi.getAxis("left").setTextPen(pg.mkPen(LABEL_COLOUR))
        self.row_min_px = QtGui.QFontMetrics(font).height()  # a row this tall shows its label whole
        self.label_points = LABEL_POINTS
        self.no_data: list[int] = []  # markers without a single sample in the take
        self.first_frame = 0  # the file's number of frame index 0
        self.rows_note = ""
        vb = pi.getViewBox()
        vb.invertY(True)
        vb.setMouseMode(pg.ViewBox.PanMode)
        self._paths: dict[str, QtWidgets.QGraphicsPathItem] = {}
        for z, s in enumerate(STATES):
            item = QtWidgets.QGraphicsPathItem()
            colour = QtGui.QColor(*STATE_COLOURS[s])
            item.setBrush(QtGui.QBrush(colour))
            pen = QtGui.QPen(colour)
            pen.setCosmetic(True)  # a one-frame gap stays one pixel wide when zoomed out
            item.setPen(pen)
            item.setZValue(10 + z)
            vb.addItem(item)
            self._paths[s] = item
        self._no_data = QtWidgets.QGraphicsPathItem()
        pen = QtGui.QPen(QtGui.QColor(*NO_DATA_COLOUR))
        pen.setCosmetic(True)
        self._no_data.setPen(pen)
        self._no_data.setBrush(QtGui.QBrush(QtGui.QColor(*NO_DATA_COLOUR), QtCore.Qt.BrushStyle.BDiagPattern))
        self._no_data.setZValue(9)
        vb.addItem(self._no_data)
        self._selected = QtWidgets.QGraphicsRectItem()
        pen = QtGui.QPen(QtGui.QColor(255, 255, 255))
        pen.setCosmetic(True)
        pen.setWidth(2)
        self._selected.setPen(pen)
        self._selected.setZValue(30)
        self._selected.hide()
        vb.addItem(self._selected)
        self._selection = QtWidgets.QGraphicsPathItem()  # the rest of the selection, e.g. a whole body part
        pen = QtGui.QPen(QtGui.QColor(235, 235, 245))
        pen.setCosmetic(True)
        pen.setWidth(1)
        pen.setStyle(QtCore.Qt.PenStyle.DashLine)
        self._selection.setPen(pen)
        self._selection.setZValue(29)
        self._selection.hide()
        vb.addItem(self._selection)
        self.selection: list[Gap] = []
        self.playhead = pg.InfiniteLine(
            0,
            angle=90,
            movable=True,
            pen=pg.mkPen(CURSOR, width=2),
            hoverPen=pg.mkPen((255, 255, 120), width=3),
        )
        self.playhead.setZValue(40)
        self.playhead.sigDragged.connect(lambda line: self.seek_requested.emit(int(round(line.value()))))
        self.playhead.sigPositionChangeFinished.connect(self._snap_playhead)
        pi.addItem(self.playhead)
        # legend as the plot title: it never covers a gap
        swatches = "&nbsp;&nbsp;&nbsp;".join(
            f"<span style='color: rgb{STATE_COLOURS[s]}'>&#9632;</span> {STATE_NAMES[s]}" for s in STATES
        )
        swatches += f"&nbsp;&nbsp;&nbsp;<span style='color: rgb{NO_DATA_COLOUR}'>&#9636;</span> no data in the take"
        self.legend_html = self.full_legend = swatches
        self.short_legend = "&nbsp;&nbsp;".join(  # for a narrow window
            f"<span style='color: rgb{STATE_COLOURS[s]}'>&#9632;</span> {STATE_NAMES[s].split(' ')[0]}" for s in STATES
        )
        pi.setTitle(swatches, size="9pt", color=(220, 220, 220))
        # says why the timeline is empty (no markers in the file, or no gaps at all)
        self.empty_note = QtWidgets.QLabel(self)
        self.empty_note.setAlignment(QtCore.Qt.AlignmentFlag.AlignCenter)
        self.empty_note.setStyleSheet("color: rgb(215, 215, 225); background: transparent; font-size: 12pt;")
        self.empty_note.hide()
        vb.sigResized.connect(self._resized)
        vb.sigYRangeChanged.connect(self._update_ticks)
        self.scene().sigMouseClicked.connect(self._clicked)
        self.scene().sigMouseMoved.connect(self._moved)

    # -- data --------------------------------------------------------------------------
    def set_session(
        self,
        session: ReviewSession,
        labels: list[str],
        n_frames: int,
        rate: float,
        no_data: list[int] | None = None,
        subjects: list[str] | None = None,
        first_frame: int = 0,
    ) -> None:
        """``no_data``: markers that have no sample at all (drawn hatched, not as gaps);
        ``subjects``: each marker's actor, whose rows are grouped together under a tinted band;
        ``first_frame``: the file's number of frame index 0, shown on the axis."""
        self.session, self.labels, self.n_frames, self.rate = session, list(labels), int(n_frames), float(rate)
        self.subjects = list(subjects) if subjects is not None else [""] * len(self.labels)
        self.first_frame = int(first_frame)
        self.frame_axis.set_offset(self.first_frame)
        self.no_data = sorted(no_data or [])
        gaps = session.gaps
        self._starts = np.fromiter((g.start for g in gaps), np.int64, len(gaps))
        self._stops = np.fromiter((g.stop for g in gaps), np.int64, len(gaps))
        self._rows = np.fromiter((g.marker for g in gaps), np.int64, len(gaps))
        self._index = {g: i for i, g in enumerate(gaps)}
        codes: dict[str, int] = {s: i for i, s in enumerate(STATES)}
        self._state = np.fromiter((codes[session.state(g)] for g in gaps), np.int8, len(gaps))
        self.subject_filter = None
        self._layout_rows()

    def subject_names(self) -> list[str]:
        return list(dict.fromkeys(s for s in self.subjects if s))

    def set_subject_filter(self, subject: str | None) -> None:
        """Show only ``subject``'s rows (None: every row)."""
        if subject == self.subject_filter or self.session is None:
            return
        self.subject_filter = subject
        self._layout_rows()

    def _layout_rows(self) -> None:
        """Rows grouped by subject (in the order each first appears), filtered, and their shapes."""
        names = self.subject_names()
        rank = {s: i for i, s in enumerate(names)}
        markers = np.arange(len(self.labels))
        if len(names) > 1:
            markers = np.array(sorted(markers, key=lambda m: (rank.get(self.subjects[m], len(names)), m)), np.int64)
        if self.subject_filter is not None:
            markers = np.array([m for m in markers if self.subjects[m] == self.subject_filter], np.int64)
        self._marker_at = markers.astype(np.int64)
        self._row_of = np.full(len(self.labels), -1, np.int64)
        self._row_of[self._marker_at] = np.arange(len(self._marker_at))
        self.row_labels = [self.labels[m] for m in self._marker_at]
        disp = self._row_of[self._rows] if len(self._rows) else self._rows
        order = np.lexsort((self._starts, disp))
        order = order[disp[order] >= 0] if len(order) else order
        self._by_row = {}
        if len(order):
            rows = disp[order]
            cuts = np.flatnonzero(np.diff(rows)) + 1
            for chunk in np.split(order, cuts):
                self._by_row[int(disp[chunk[0]])] = chunk
        M, n_frames = len(self.row_labels), self.n_frames
        vb = self.getPlotItem().getViewBox()
        vb.setLimits(xMin=-0.05 * n_frames - 10, xMax=1.05 * n_frames + 10, yMin=-1, yMax=max(M, 1), minXRange=10)
        vb.setRange(xRange=(0, max(n_frames, 1)), yRange=(-0.6, M - 0.4), padding=0)
        self._fit_rows()
        nd = self._row_of[np.asarray(self.no_data, np.int64)] if self.no_data else np.zeros(0, np.int64)
        nd = nd[nd >= 0]
        self._no_data.setPath(rect_path(np.zeros(len(nd)), np.full(len(nd), max(n_frames, 1)), nd))
        self._draw_bands(names)
        self._selected.hide()
        self._selection.hide()
        self.selection = []
        self._update_note()
        self._update_ticks()
        self.redraw()

    def _draw_bands(self, names: list[str]) -> None:
        """A faint band in each subject's colour behind its rows (only where actors share the take)."""
        vb = self.getPlotItem().getViewBox()
        for b in self._bands:
            vb.removeItem(b)
        self._bands = []
        if len(names) < 2:
            return
        for i, s in enumerate(names):
            rows = [r for r, m in enumerate(self._marker_at) if self.subjects[m] == s]
            if not rows:
                continue
            band = QtWidgets.QGraphicsRectItem(
                -0.05 * self.n_frames - 10, rows[0] - 0.5, 1.1 * self.n_frames + 20, rows[-1] - rows[0] + 1
            )
            colour = QtGui.QColor(*subject_colour(i), 28)
            band.setBrush(QtGui.QBrush(colour))
            band.setPen(QtGui.QPen(QtCore.Qt.PenStyle.NoPen))
            band.setZValue(-5)
            band.setToolTip(s)
            vb.addItem(band)
            self._bands.append(band)

    def _update_note(self) -> None:
        if self.session is None:
            text = ""
        elif not self.labels:
            text = "This take has no marker data (0 points): nothing to review or fill."
        elif not self.row_labels:
            text = f"No markers of {self.subject_filter} in this take."
        elif not self.session.gaps and self.no_data:
            text = f"No gaps to fill. {len(self.no_data)} marker(s) have no data at all in this take (hatched)."
        elif not self.session.gaps:
            text = f"No gaps: all {len(self.labels)} markers are complete in every frame."
        else:
            text = ""
        self.empty_note.setText(text)
        self.empty_note.setVisible(bool(text))
        self._place_note()

    def _place_note(self) -> None:
        note = self.__dict__.get("empty_note")  # pyqtgraph resizes before __init__ has made it
        if note is not None:
            note.setGeometry(0, 0, self.width(), self.height())

    def resizeEvent(self, ev) -> None:
        super().resizeEvent(ev)
        self._place_note()

    def _row_px(self) -> float:
        vb = self.getPlotItem().getViewBox()
        _, (y0, y1) = vb.viewRange()
        return vb.height() / max(y1 - y0, 1e-9)

    def _fit_rows(self) -> None:
        """Never start with rows too thin to label: show the top rows and let the rest scroll."""
        vb = self.getPlotItem().getViewBox()
        M = len(self.row_labels)
        if M == 0 or vb.height() < 20:
            return
        (_, _), (y0, y1) = vb.viewRange()
        fit = vb.height() / self.row_min_px
        if fit < y1 - y0:
            top = max(-0.6, min(y0, M - 0.4 - fit))
            vb.setYRange(top, top + fit, padding=0)

    def show_rows_that_fit(self) -> None:
        """From the first row, as many rows as fit with whole labels (all of them when they do)."""
        M = len(self.row_labels)
        if M:
            self.getPlotItem().getViewBox().setYRange(-0.6, M - 0.4, padding=0)
            self._fit_rows()
            self._update_ticks()

    def _resized(self, *_) -> None:
        self._fit_rows()
        self._update_ticks()

    def _update_ticks(self, *_) -> None:
        """Label every row when there is room (the view opens that way), else every n-th
        (only when the technician zooms the rows out), so labels never overlap."""
        vb = self.getPlotItem().getViewBox()
        _, (y0, y1) = vb.viewRange()
        step = max(1, int(np.ceil(self.row_min_px / max(self._row_px(), 1e-9) - 0.02)))  # 9.99 px rows are 10
        self.label_step = step
        self._fit_label_font()
        self.getPlotItem().getAxis("left").setTicks(
            [[(i, lab) for i, lab in enumerate(self.row_labels) if i % step == 0], []]
        )
        M = len(self.row_labels)
        first, last = max(0, int(np.ceil(y0))), min(M - 1, int(np.floor(y1)))
        note = (
            f"rows {first + 1}-{last + 1} of {M} (Shift+wheel or drag to scroll)"
            if M and (first > 0 or last < M - 1)
            else ""
        )
        if note and self._title_px(note) > self.width() - 24:  # a narrow window: the hint goes
            note = note.partition(" (")[0]
        legend = self.full_legend if self._title_px(note) <= self.width() - 24 else self.short_legend
        if legend != self.legend_html:
            self.legend_html, self.rows_note = legend, "\x00"  # redrawn below
        if note != self.rows_note:
            self.rows_note = note
            self.getPlotItem().setTitle(
                self.legend_html + (f"&nbsp;&nbsp;&nbsp;|&nbsp;&nbsp;{note}" if note else ""),
                size="9pt",
                color=(220, 220, 220),
            )

    def _title_px(self, note: str) -> int:
        """The title's width in pixels (legend and ``note``), as the 9 pt title draws it."""
        font = QtGui.QFont()
        font.setPointSizeF(9.0)
        names = "   ".join(f"# {STATE_NAMES[s]}" for s in STATES) + "   # no data in the take"
        return QtGui.QFontMetrics(font).horizontalAdvance(f"{names}   |  {note}")

    def _fit_label_font(self) -> None:
        """The largest label size (up to LABEL_MAX_POINTS) whose line fits a row as drawn now."""
        row = self._row_px()
        points = LABEL_POINTS
        p = LABEL_MAX_POINTS
        while p > LABEL_POINTS:
            f = QtGui.QFont()
            f.setPointSizeF(p)
            if QtGui.QFontMetrics(f).height() <= row:
                points = p
                break
            p -= 0.5
        if points != self.label_points:
            self.label_points = points
            font = QtGui.QFont()
            font.setPointSizeF(points)
            self.getPlotItem().getAxis("left").setStyle(tickFont=font)

    def update_gaps(self, gaps: list[Gap]) -> None:
        if self.session is None:
            return
        codes: dict[str, int] = {s: i for i, s in enumerate(STATES)}
        for g in gaps:
            i = self._index.get(g)
            if i is not None:
                self._state[i] = codes[self.session.state(g)]
        self.redraw()

    def redraw(self) -> None:
        t0 = time.perf_counter()
        for code, s in enumerate(STATES):
            disp = self._row_of[self._rows] if len(self._rows) else self._rows
            sel = (self._state == code) & (disp >= 0)
            self._paths[s].setPath(rect_path(self._starts[sel], self._stops[sel], disp[sel]))
        self.draw_seconds = time.perf_counter() - t0

    def drawn_gaps(self) -> dict[str, list[Gap]]:
        """What the shapes were built from, per state (for tests and the status bar)."""
        out: dict[str, list[Gap]] = {}
        for code, s in enumerate(STATES):
            sel = np.flatnonzero(self._state == code)
            out[s] = [Gap(int(self._rows[i]), int(self._starts[i]), int(self._stops[i])) for i in sel]
        return out

    def path_counts(self) -> dict[str, int]:
        """Closed rectangles in each state's path, counted from the painted path itself."""
        return {
            s: sum(1 for i in range(p.path().elementCount()) if p.path().elementAt(i).isMoveTo())
            for s, p in self._paths.items()
        }

    # -- view --------------------------------------------------------------------------
    def set_frame(self, frame: int) -> None:
        if not self.playhead.moving:
            self.playhead.blockSignals(True)
            self.playhead.setValue(frame)
            self.playhead.blockSignals(False)

    def _snap_playhead(self, line) -> None:
        """A drag ends on a whole frame inside the take (it may be let go past either end)."""
        frame = int(min(max(round(line.value()), 0), max(self.n_frames - 1, 0)))
        self.seek_requested.emit(frame)
        if line.value() != frame:
            line.blockSignals(True)
            line.setValue(frame)
            line.blockSignals(False)

    def select(self, gap: Gap | None, also: list[Gap] | tuple[Gap, ...] = ()) -> None:
        """Outline ``gap`` (the one under review) and, more thinly, the rest of the selection
        (``also``: its group, or rows picked together in the table)."""
        others = [g for g in also if g != gap]
        self.selection = ([gap] if gap is not None else []) + others
        if others:
            st = np.array([g.start for g in others])
            sp = np.array([g.stop for g in others])
            rows = np.array([g.marker for g in others], dtype=float)
            self._selection.setPath(rect_path(st - 0.5, sp + 0.5, rows))
            self._selection.show()
        else:
            self._selection.hide()
        if gap is None:
            self._selected.hide()
            return
        row = self.row_of(gap.marker)
        if row < 0:  # filtered out
            self._selected.hide()
            return
        self._selected.setRect(QtCore.QRectF(gap.start, row - ROW_HALF - 0.08, gap.frames, 2 * ROW_HALF + 0.16))
        self._selected.show()

    def marker_in_row(self, row: int) -> int:
        """The marker drawn in ``row`` (-1: no such row)."""
        return int(self._marker_at[row]) if 0 <= row < len(self._marker_at) else -1

    def row_of(self, marker: int) -> int:
        """The row a marker is drawn in, -1 when the subject filter hides it."""
        return int(self._row_of[marker]) if 0 <= marker < len(self._row_of) else -1

    def show_gap(self, gap: Gap, margin: int | None = None) -> None:
        """Scroll (without zooming in further than needed) so ``gap`` is visible."""
        vb = self.getPlotItem().getViewBox()
        (x0, x1), (y0, y1) = vb.viewRange()
        if gap.start < x0 or gap.stop > x1:
            width = max(x1 - x0, gap.frames * 1.5)
            mid = (gap.start + gap.stop) / 2
            vb.setXRange(mid - width / 2, mid + width / 2, padding=0)
        row = self.row_of(gap.marker)
        if row >= 0 and not y0 + 0.4 <= row <= y1 - 0.4:  # scroll the rows (keeping their height) to the gap's row
            span = y1 - y0
            top = min(max(row - span / 2, -0.6), max(len(self.row_labels) - 0.4 - span, -0.6))
            vb.setYRange(top, top + span, padding=0)

    def gap_at(self, frame: float, row: float) -> Gap | None:
        r = int(round(row))
        if abs(row - r) > ROW_HALF + 0.1 or r not in self._by_row:
            return None
        idx = self._by_row[r]
        k = int(np.searchsorted(self._starts[idx], frame, side="right")) - 1
        if k < 0:
            return None
        i = idx[k]
        tol = self._pixel_frames() * 2  # tiny gaps stay clickable when zoomed out
        if self._starts[i] - tol <= frame < self._stops[i] + tol:
            return Gap(int(self._rows[i]), int(self._starts[i]), int(self._stops[i]))
        if k + 1 < len(idx) and self._starts[idx[k + 1]] - tol <= frame:
            j = idx[k + 1]
            return Gap(int(self._rows[j]), int(self._starts[j]), int(self._stops[j]))
        return None

    def _pixel_frames(self) -> float:
        vb = self.getPlotItem().getViewBox()
        (x0, x1), _ = vb.viewRange()
        return (x1 - x0) / max(vb.width(), 1.0)

    def describe(self, gap: Gap) -> str:
        label = self.labels[gap.marker] if gap.marker < len(self.labels) else gap.marker
        state = self.session.state(gap) if self.session else ""
        first = self.first_frame
        return (
            f"{label}: frames {first + gap.start}..{first + gap.stop - 1} ({gap.frames} frames, "
            f"{gap.start / self.rate:.2f}-{gap.stop / self.rate:.2f} s, {gap.frames / self.rate:.2f} s) - {state}"
        )

    def _clicked(self, ev) -> None:
        if ev.button() != QtCore.Qt.MouseButton.LeftButton or self.session is None:
            return
        vb = self.getPlotItem().getViewBox()
        if not vb.sceneBoundingRect().contains(ev.scenePos()):
            return
        p = vb.mapSceneToView(ev.scenePos())
        gap = self.gap_at(p.x(), p.y())
        if gap is not None:
            self.gap_clicked.emit(gap)
        self.seek_requested.emit(int(round(p.x())))

    def _moved(self, scene_pos) -> None:
        vb = self.getPlotItem().getViewBox()
        if self.session is None or not vb.sceneBoundingRect().contains(scene_pos):
            return
        p = vb.mapSceneToView(scene_pos)
        gap = self.gap_at(p.x(), p.y())
        text = self.describe(gap) if gap is not None else ""
        row = int(round(p.y()))
        marker = int(self._marker_at[row]) if 0 <= row < len(self._marker_at) else -1
        if gap is None and marker in self.no_data:
            text = f"{self.labels[marker]}: no data in the whole take (nothing to fill from)"
        if text != self.hover_text:
            self.hover_text = text
            if text:
                QtWidgets.QToolTip.showText(QtGui.QCursor.pos(), text, self)
            else:
                QtWidgets.QToolTip.hideText()
