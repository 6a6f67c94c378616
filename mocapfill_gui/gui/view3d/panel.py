"""The 3-D view with its controls: how the neighbour poses show, the trail, and a legend.

The legend lies over the top of the view (it takes no room from it); the neighbour poses are
overlaid on the actor, or side by side in a grid beside the view, or hidden.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.settings import AppSettings
from mocapfill_gui.gui.style import ACCEPTED_RGBA, CANDIDATE_RGBA, HINT_TEXT, LEGEND, NEIGHBOUR, OTHER_RGBA, VISIBLE
from mocapfill_gui.gui.view3d.neighbour_grid import NeighbourGrid
from mocapfill_gui.gui.view3d.view import NEIGHBOUR_MODES, View3D

MODE_TEXT = {"overlay": "overlaid", "side": "side by side", "off": "hidden"}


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
        _swatch(NEIGHBOUR, "neighbours", "&#9473;"),
    ]
    return "&nbsp;&nbsp;&nbsp; ".join(items)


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
        self.trail = QtWidgets.QCheckBox("trail")
        self.trail.setChecked(True)
        self.trail.setToolTip(
            "the selected markers' paths through the gap: data in their colour, fills in orange/green"
        )
        self.hint = QtWidgets.QLabel("hover: label · click: review its gap")
        self.hint.setStyleSheet(f"color: {HINT_TEXT};")
        self.hint.setMinimumWidth(0)  # a narrow view gives up the hint first
        self.hint.setSizePolicy(QtWidgets.QSizePolicy.Policy.Ignored, QtWidgets.QSizePolicy.Policy.Preferred)
        bar = QtWidgets.QHBoxLayout()
        bar.setContentsMargins(4, 1, 4, 1)
        bar.addWidget(QtWidgets.QLabel("Neighbours"))
        bar.addWidget(self.mode)
        bar.addWidget(self.trail)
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
        self.grid.setVisible(mode == "side")
        if mode == "side":
            total = max(self.split.width(), 2)
            self.split.setSizes([total // 2, total - total // 2])
        self.mode_changed.emit(mode)

    def save_state(self, s: AppSettings) -> None:
        s.set(keys.NEIGHBOURS, self.view.neighbour_mode)
        s.set(keys.TRAIL, self.trail.isChecked())

    def restore_state(self, s: AppSettings) -> None:
        self.set_mode(s.get(keys.NEIGHBOURS))
        self.trail.setChecked(s.get(keys.TRAIL))
