"""The 3-D view with its controls: how the neighbour poses show, the trail, framing the gap,
and a legend.

The legend lies over the top of the view (it takes no room from it); the neighbour poses are
overlaid on the actor, or side by side in a grid beside the view (which keeps more than half
the room), or hidden. The trail follows the marker under review; Shift+click on "trail"
draws every selected marker's.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.settings import AppSettings
from mocapfill_gui.gui.style import (
    ACCEPTED_RGBA,
    BONE_BAD_RGBA,
    CANDIDATE_RGBA,
    HINT_TEXT,
    LEGEND,
    NEIGHBOUR,
    OTHER_RGBA,
    VISIBLE,
)
from mocapfill_gui.gui.view3d.neighbour_grid import NeighbourGrid
from mocapfill_gui.gui.view3d.view import NEIGHBOUR_MODES, View3D

MODE_TEXT = {"overlay": "overlaid", "side": "side by side", "off": "hidden"}
SIDE_VIEW_SHARE = 0.58  # side by side: the main view keeps this much of the row
TRAIL_TIP = (
    "the marker under review: its path through the gap (data in its colour, the fill in orange/green). "
    "Shift+click: every selected marker's path"
)


def _swatch(rgba, text: str, glyph: str = "&#9679;") -> str:
    """One legend item that never breaks across lines (a narrow view wraps between items only)."""
    r, g, b = (int(255 * c) for c in rgba[:3])
    words = text.replace(" ", "&nbsp;")
    return f"<span style='white-space: nowrap'><span style='color: rgb({r},{g},{b})'>{glyph}</span>&nbsp;{words}</span>"


def legend_html() -> str:
    items = [
        _swatch(VISIBLE, "seen"),
        _swatch(CANDIDATE_RGBA, "candidate"),
        _swatch(ACCEPTED_RGBA, "accepted"),
        _swatch(OTHER_RGBA, "B: other candidate"),
        _swatch(BONE_BAD_RGBA, "bone off its length", "&#9473;"),
        _swatch(NEIGHBOUR, "neighbours", "&#9473;"),
    ]
    return "&nbsp;&nbsp;&nbsp; ".join(items)


class TrailBox(QtWidgets.QCheckBox):
    """ "trail" on or off; Shift+click switches between the marker under review and every selected one."""

    all_toggled = QtCore.Signal(bool)

    def __init__(self, parent=None):
        super().__init__("trail", parent)
        self.all = False
        self.setChecked(True)
        self.setToolTip(TRAIL_TIP)

    def set_all(self, on: bool) -> None:
        if bool(on) != self.all:
            self.all = bool(on)
            self.setText("trails: all" if self.all else "trail")
            self.all_toggled.emit(self.all)

    def mouseReleaseEvent(self, ev: QtGui.QMouseEvent) -> None:
        shift = bool(ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier)
        if ev.button() == QtCore.Qt.MouseButton.LeftButton and shift and self.rect().contains(ev.position().toPoint()):
            self.setDown(False)
            self.set_all(not self.all)
            self.setChecked(True)
            ev.accept()
            return
        super().mouseReleaseEvent(ev)


class View3DPanel(QtWidgets.QWidget):
    mode_changed = QtCore.Signal(str)

    def __init__(self, view: View3D | None = None, parent=None):
        super().__init__(parent)
        self.view = view or View3D()
        self.grid = NeighbourGrid(self.view)
        self.mode = QtWidgets.QComboBox()
        for m in NEIGHBOUR_MODES:
            self.mode.addItem(MODE_TEXT[m], m)
        self.mode.setToolTip("the database poses behind a prior fill: on the actor, side by side, or hidden")
        self.mode.currentIndexChanged.connect(lambda _i: self.set_mode(self.mode.currentData()))
        self.trail = TrailBox()
        self.trail.all_toggled.connect(self.view.set_trail_all)
        self.frame_btn = QtWidgets.QToolButton()
        self.frame_btn.setText("frame gap")
        self.frame_btn.setToolTip("centre and zoom on the selected markers at the playhead (G)")
        self.frame_btn.clicked.connect(self.frame_gap)
        self.hint = QtWidgets.QLabel("hover: label · click: review its gap")
        self.hint.setStyleSheet(f"color: {HINT_TEXT};")
        self.hint.setMinimumWidth(0)  # a narrow view gives up the hint first
        self.hint.setSizePolicy(QtWidgets.QSizePolicy.Policy.Ignored, QtWidgets.QSizePolicy.Policy.Preferred)
        bar = QtWidgets.QHBoxLayout()
        bar.setContentsMargins(4, 1, 4, 1)
        bar.addWidget(QtWidgets.QLabel("Neighbours"))
        bar.addWidget(self.mode)
        bar.addWidget(self.trail)
        bar.addWidget(self.frame_btn)
        bar.addStretch(1)
        bar.addWidget(self.hint)
        self.split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Horizontal)
        self.split.addWidget(self.view)
        self.split.addWidget(self.grid)
        self.split.setChildrenCollapsible(False)
        self.grid.hide()
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addLayout(bar)
        lay.addWidget(self.split, 1)
        # the legend over the top of the view: it costs the view no room
        self.legend = QtWidgets.QLabel(legend_html(), self.view)
        self.legend.setWordWrap(True)
        self.legend.setStyleSheet(LEGEND)
        self.legend.setAttribute(QtCore.Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self.view.installEventFilter(self)

    def eventFilter(self, obj, ev) -> bool:
        if obj is self.view and ev.type() == QtCore.QEvent.Type.Resize:
            self._place_legend()
        return False

    def _place_legend(self) -> None:
        w = self.view.width()
        self.legend.setFixedWidth(w)
        self.legend.setFixedHeight(self.legend.heightForWidth(w))
        self.legend.move(0, 0)
        self.legend.raise_()

    def set_mode(self, mode: str) -> None:
        mode = mode if mode in NEIGHBOUR_MODES else "overlay"
        if self.mode.currentData() != mode:
            self.mode.blockSignals(True)
            self.mode.setCurrentIndex(NEIGHBOUR_MODES.index(mode))
            self.mode.blockSignals(False)
        self.view.set_neighbour_mode(mode)
        shown = self.grid.isVisible()
        self.grid.setVisible(mode == "side")
        if mode == "side" and not shown:  # the main view keeps more than half the room
            total = max(self.split.width(), 2)
            main = int(SIDE_VIEW_SHARE * total)
            self.split.setSizes([main, total - main])
        self.mode_changed.emit(mode)

    def frame_gap(self) -> bool:
        """G: the camera on the selected markers at the playhead."""
        return self.view.frame_gap()

    def save_state(self, s: AppSettings) -> None:
        s.set(keys.NEIGHBOURS, self.view.neighbour_mode)
        s.set(keys.TRAIL, self.trail.isChecked())
        s.set(keys.TRAIL_ALL, self.trail.all)

    def restore_state(self, s: AppSettings) -> None:
        self.set_mode(s.get(keys.NEIGHBOURS))
        self.trail.setChecked(s.get(keys.TRAIL))
        self.trail.set_all(s.get(keys.TRAIL_ALL))
