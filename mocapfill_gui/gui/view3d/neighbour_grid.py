"""The neighbour poses of the current frame side by side (small multiples), heaviest first.

Overlaid on the actor, k poses hide each other and the fill. Here each of the heaviest
neighbours gets a cell of its own, seen from the 3-D view's camera direction, with the actor's
pose faint behind it and the filled markers marked: the neighbour's in teal, the fill's in its
state's colour, so the technician sees which database poses agree with the fill and which
pull it away. Each cell names its take, the frame in it and the neighbour's weight in the
fill on a band of its own above the figure, at a size that reads. Drawn with QPainter (no
extra GL context), redrawn when the 3-D view changes.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui.style import ACCEPTED_RGBA, CANDIDATE_RGBA, NEIGHBOUR
from mocapfill_gui.gui.view3d.view import ACCEPTED_FILL, CANDIDATE_FILL, View3D

MAX_CELLS = 8
TITLE_PT = 8.5  # the cell's take, frame and weight: legible at the cells' size


def _qcolor(rgba, alpha: float | None = None) -> QtGui.QColor:
    c = QtGui.QColor.fromRgbF(*rgba[:3])
    c.setAlphaF(rgba[3] if alpha is None else alpha)
    return c


def layout_cells(n: int, width: float, height: float, aspect: float = 0.7) -> tuple[int, int]:
    """(columns, rows) giving ``n`` cells of width/height near ``aspect`` the largest size."""
    best, choice = -1.0, (1, max(n, 1))
    for cols in range(1, max(n, 1) + 1):
        rows = math.ceil(n / cols)
        w, h = width / cols, height / rows
        size = min(w, h * aspect)  # the figure fits a cell of this width
        if size > best:
            best, choice = size, (cols, rows)
    return choice


class NeighbourGrid(QtWidgets.QWidget):
    def __init__(self, view: View3D, parent=None):
        super().__init__(parent)
        self.view = view
        self.cells: list[tuple[str, float]] = []  # (source and frame, weight) drawn, heaviest first
        self.titles: list[tuple[str, ...]] = []  # each cell's title lines as drawn (the take elided to fit)
        self.total = 0  # neighbours the frame has
        self.setMinimumSize(100, 120)  # a narrow window: one column of cells
        self.setSizePolicy(QtWidgets.QSizePolicy.Policy.Expanding, QtWidgets.QSizePolicy.Policy.Expanding)
        view.drawn.connect(self.update)

    def _rotation(self) -> np.ndarray:
        m = np.array(self.view.viewMatrix().data(), dtype=np.float64).reshape(4, 4).T
        return m[:3, :3]

    def paintEvent(self, _ev) -> None:
        p = QtGui.QPainter(self)
        p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing)
        p.fillRect(self.rect(), QtGui.QColor(32, 34, 41))
        got = self.view.neighbour_poses() if self.view.positions is not None else None
        self.cells, self.titles, self.total = [], [], 0
        if got is None:
            p.setPen(QtGui.QColor(170, 170, 185))
            p.drawText(
                self.rect().adjusted(8, 8, -8, -8),
                int(QtCore.Qt.AlignmentFlag.AlignCenter | QtCore.Qt.TextFlag.TextWordWrap),
                "Neighbour poses side by side: select a gap filled by the prior (or auto:prior) and move the "
                "playhead into it.",
            )
            p.end()
            return
        poses, weight, names = got
        self.total = len(weight)
        order = np.argsort(-weight)[:MAX_CELLS]
        cols, rows = layout_cells(len(order), self.width(), self.height() - 16)
        cw, ch = self.width() / cols, (self.height() - 16) / rows
        rot = self._rotation()
        v = self.view
        positions = v.positions
        assert positions is not None  # neighbour poses are only found with a take shown
        f = min(v.frame, positions.shape[0] - 1)
        actor = positions[f] * v.scale
        kind = v._kind(f)
        marked = [m for m in v.group_markers() if 0 <= m < len(actor)]
        # one scale for every cell: the figures compare at the same size
        flat = [(q @ rot.T)[:, :2] for q in poses[order]]
        extent = max((np.nanmax(a[:, 1]) - np.nanmin(a[:, 1]) for a in flat if np.isfinite(a).any()), default=1.0)
        title = QtGui.QFont(p.font())
        title.setPointSizeF(TITLE_PT)
        fm = QtGui.QFontMetrics(title)
        # frame and weight on one line where the cells are wide enough for it, else one line each
        sample = f"frame {max((n.frame for n in names), default=0)} · w 0.00"
        split = fm.horizontalAdvance(sample) > cw - 12
        band = (3 if split else 2) * fm.height() + 4  # the title band over each figure
        scale = 0.88 * max(ch - band - 4, 10.0) / max(extent, 1.0)
        for n, i in enumerate(order):
            r, c = divmod(n, cols)
            cell = QtCore.QRectF(c * cw, r * ch, cw, ch).adjusted(2, 2, -2, -2)
            src = names[i]
            where, how = f"frame {src.frame}", f"w {float(weight[i]):.2f}"
            lines = (f"{n + 1}. {src.take}", where, how) if split else (f"{n + 1}. {src.take}", f"{where} · {how}")
            self.titles.append(self._cell(p, cell, poses[i], actor, kind, marked, rot, scale, lines))
            self.cells.append((str(src), float(weight[i])))
        p.setPen(QtGui.QColor(160, 160, 175))
        footer = f"{len(order)} heaviest of {self.total} neighbour poses at this frame (weight in the fill)"
        if p.fontMetrics().horizontalAdvance(footer) > self.width() - 8:
            footer = f"{len(order)} of {self.total} poses, heaviest first"
        p.drawText(
            QtCore.QRectF(4, self.height() - 16, self.width() - 8, 16),
            int(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignVCenter),
            p.fontMetrics().elidedText(footer, QtCore.Qt.TextElideMode.ElideRight, self.width() - 8),
        )
        p.end()

    def _cell(self, p, cell, pose, actor, kind, marked, rot, scale, lines: tuple[str, ...]) -> tuple[str, ...]:
        """One neighbour's figure in ``cell`` under its title lines; returns them as drawn."""
        p.setPen(QtGui.QPen(QtGui.QColor(60, 62, 72)))
        p.setBrush(QtGui.QColor(40, 42, 50))
        p.drawRoundedRect(cell, 3, 3)
        font = QtGui.QFont(p.font())
        font.setPointSizeF(TITLE_PT)
        fm = QtGui.QFontMetrics(font)
        band = len(lines) * fm.height() + 4
        shown = tuple(fm.elidedText(t, QtCore.Qt.TextElideMode.ElideRight, int(cell.width()) - 8) for t in lines)
        ok = np.isfinite(pose).all(axis=1)
        if ok.any():
            body = cell.adjusted(0, band, 0, 0)
            p.save()
            p.setClipRect(body)  # a neighbour reaching out of its cell stays in it
            self._figure(p, body, pose, actor, kind, marked, rot, scale, ok)
            p.restore()
        p.setPen(QtCore.Qt.PenStyle.NoPen)
        p.setBrush(QtGui.QColor(24, 25, 31, 220))  # the title on a band of its own: never over the figure
        p.drawRoundedRect(QtCore.QRectF(cell.left(), cell.top(), cell.width(), band), 3, 3)
        p.setFont(font)
        top = cell.adjusted(4, 2, -4, 0)
        flags = int(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignTop)
        for j, text in enumerate(shown):  # the take in white, where and how much in the neighbours' teal
            p.setPen(QtGui.QColor(235, 235, 242) if j == 0 else QtGui.QColor(*(int(255 * c) for c in NEIGHBOUR[:3])))
            p.drawText(top.adjusted(0, j * fm.height(), 0, 0), flags, text)
        return shown

    def _figure(self, p, body, pose, actor, kind, marked, rot, scale, ok) -> None:
        centre = pose[ok].mean(axis=0)

        def to_screen(q: np.ndarray) -> np.ndarray:
            xy = ((q - centre) @ rot.T)[:, :2] * scale
            return np.c_[body.center().x() + xy[:, 0], body.center().y() - xy[:, 1]]

        sticks = self.view.sticks
        for pts, pen in (
            (to_screen(actor), QtGui.QPen(QtGui.QColor(150, 155, 170, 70), 1.2)),
            (to_screen(pose), QtGui.QPen(_qcolor(NEIGHBOUR, 0.95), 1.6)),
        ):
            p.setPen(pen)
            for a, b in sticks:
                if np.isfinite(pts[a]).all() and np.isfinite(pts[b]).all():
                    p.drawLine(QtCore.QPointF(*pts[a]), QtCore.QPointF(*pts[b]))
        mine, fill = to_screen(pose), to_screen(actor)
        p.setPen(QtCore.Qt.PenStyle.NoPen)
        for m in marked:
            if np.isfinite(mine[m]).all():
                p.setBrush(_qcolor(NEIGHBOUR, 1.0))
                p.drawEllipse(QtCore.QPointF(*mine[m]), 3.0, 3.0)
            if np.isfinite(fill[m]).all() and kind[m] in (CANDIDATE_FILL, ACCEPTED_FILL):
                p.setBrush(_qcolor(CANDIDATE_RGBA if kind[m] == CANDIDATE_FILL else ACCEPTED_RGBA))
                p.drawEllipse(QtCore.QPointF(*fill[m]), 3.0, 3.0)
