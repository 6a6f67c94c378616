"""The window's layout: a first start sized to the screen, a right-hand
column whose Fill panel scrolls rather than squeezing the gap table, and docks that give
extra height to the table when the window grows again (no empty band between them).

At 1024 x 700 the Fill panel keeps its controls reachable (it scrolls) and the gap table keeps
at least ``MIN_TABLE_ROWS`` rows; a window made larger again lays out as it was first.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui.table import columns as table_columns
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.shell import Shell

FIRST_SIZE = (1500, 920)
MIN_TABLE_ROWS = 8
RIGHT_DOCK_SHARE = 0.38  # at most this much of the window's width for the right-hand docks
NARROW = 1280  # below this window width, the right-hand docks get at most NARROW_SHARE (the table scrolls)
NARROW_SHARE = 0.37
BOTTOM_SHARE = 0.4  # of the bottom row for the 3-D view; the rest for the curves
TIMELINE_SHARE = (0.45, 0.64)  # of the central area's height, until the technician sets it
BOTTOM_MIN_PX = 300  # the 3-D view and the curves keep this much (five strips that can be read) ...
TIMELINE_MIN_SHARE = 0.4  # ... as long as the timeline keeps this share: it scrolls its rows


class FillDockArea(QtWidgets.QScrollArea):
    """Scrolls the candidate box and the fill panel when the window is short; never taller
    than they need, so a window growing again gives its height to the gap table."""

    content_changed = QtCore.Signal()  # the content's height changed (the dock may fit it again)

    def eventFilter(self, obj: QtCore.QObject, ev: QtCore.QEvent) -> bool:
        if obj is self.widget() and ev.type() == QtCore.QEvent.Type.LayoutRequest:
            self.updateGeometry()
            self.content_changed.emit()
        return False

    def sizeHint(self) -> QtCore.QSize:
        content = self.widget()
        inner = content.sizeHint() if content is not None else QtCore.QSize(300, 300)
        return QtCore.QSize(inner.width() + self.verticalScrollBar().sizeHint().width(), inner.height() + 2)

    def minimumSizeHint(self) -> QtCore.QSize:
        """Short (it scrolls), but as wide as its content with the scroll bar beside it: the
        controls are never cut at the right edge."""
        content = self.widget()
        inner = content.minimumSizeHint().width() if content is not None else 220
        return QtCore.QSize(inner + self.verticalScrollBar().sizeHint().width() + 2, 120)


class WindowLayout(Part):
    def __init__(self, win: Shell) -> None:
        super().__init__(win)
        self.restored = False  # the window's docks came from the saved settings
        self.split_touched = False  # the technician moved the timeline's divider (or it was restored)
        self.bottom_touched = False  # the same for the divider between the 3-D view and the curves

    def fill_dock_area(self) -> FillDockArea:
        """The candidate box over the fill panel, scrolling when the window is short."""
        win = self.win
        inner = QtWidgets.QWidget()
        lay = QtWidgets.QVBoxLayout(inner)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        lay.addWidget(win.candidate_box)
        # the box keeps the height its lines need; the panel below takes what is left
        policy = QtWidgets.QSizePolicy.Policy
        win.candidate_box.setSizePolicy(policy.Preferred, policy.Minimum)
        lay.addWidget(win.fill_panel)
        area = FillDockArea()
        area.setWidget(inner)
        inner.installEventFilter(area)
        area.content_changed.connect(lambda: QtCore.QTimer.singleShot(0, self.fit_right_column))
        area.setWidgetResizable(True)
        area.setFrameShape(QtWidgets.QFrame.Shape.NoFrame)
        area.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        # as tall as its content and no taller: extra height goes to the gap table
        area.setSizePolicy(policy.Preferred, policy.Maximum)
        win.table.setMinimumHeight(self._table_min_height())
        return area

    def _table_min_height(self) -> int:
        """Room for ``MIN_TABLE_ROWS`` rows besides the filter row, the header, a horizontal
        scroll bar and the decision buttons."""
        t = self.win.table
        row = max(t.view.fontMetrics().height() + 6, t.view.sizeHintForRow(0))  # a tree row: the font and margins
        rows = row * MIN_TABLE_ROWS
        header = t.view.header().sizeHint().height()
        bar = t.view.style().pixelMetric(QtWidgets.QStyle.PixelMetric.PM_ScrollBarExtent)
        return rows + header + bar + t.filter.sizeHint().height() + t.accept_btn.sizeHint().height() + 24

    def arrange_table(self) -> None:
        table_columns.arrange(self.win.table.view, self.win.settings)

    def fit_table(self) -> None:
        """Column widths from the font; a first start makes the dock wide enough for them."""
        win, session = self.win, self.state.session
        labels = session.labels if session is not None else []
        need = table_columns.fit(win.table.view, labels)
        if not self.restored:
            share = NARROW_SHARE if win.width() < NARROW else RIGHT_DOCK_SHARE
            width = int(min(max(need, 470), share * win.width()))
            win.resizeDocks([win.table_dock], [width], QtCore.Qt.Orientation.Horizontal)

    def fit_right_column(self) -> None:
        """The Fill dock as tall as its content where the window has room, the gap table the
        rest (and at least ``MIN_TABLE_ROWS`` rows): growing the window again gives the height
        back to the table, never to an empty band under the fill panel."""
        win = self.win
        fill, table = win.fill_dock, win.table_dock
        if fill.isFloating() or table.isFloating() or not (fill.isVisible() and table.isVisible()):
            return
        if win.tabifiedDockWidgets(fill) or win.dockWidgetArea(fill) != win.dockWidgetArea(table):
            return
        if abs(fill.x() - table.x()) > 2:  # side by side, not stacked: nothing to share
            return
        total = fill.height() + table.height()
        chrome = fill.height() - win.fill_area.height()  # the dock's title bar
        want = min(win.fill_area.sizeHint().height() + chrome, total - win.table.minimumHeight() - chrome)
        want = max(want, 120 + chrome)
        if abs(fill.height() - want) > 2:
            win.resizeDocks([fill, table], [want, total - want], QtCore.Qt.Orientation.Vertical)

    def fit_timeline(self) -> None:
        """Until the technician moves the divider (or a saved layout says where it goes), the
        timeline gets the height that labels every marker row, within TIMELINE_SHARE of the
        central area; the 3-D view and the curves get the rest, and at least BOTTOM_MIN_PX in a
        short window (a laptop's 700 px), where the timeline scrolls its rows instead."""
        win = self.win
        if self.split_touched or self.state.take is None:
            return
        tl = win.timeline
        vb = tl.getPlotItem().getViewBox()
        total = sum(win.split.sizes())
        if total < 200 or vb.height() < 20:
            return
        chrome = tl.height() - vb.height()
        want = len(tl.row_labels) * tl.row_min_px + chrome + 4
        want = min(max(want, TIMELINE_SHARE[0] * total), TIMELINE_SHARE[1] * total)
        want = int(max(min(want, total - BOTTOM_MIN_PX), TIMELINE_MIN_SHARE * total))
        if abs(win.split.sizes()[0] - want) > 2:
            win.split.setSizes([want, total - want])
            QtCore.QTimer.singleShot(0, self._refit_rows)  # the rows the taller view has room for

    def _refit_rows(self) -> None:
        self.win.timeline.show_rows_that_fit()
        if self.state.selected is not None:  # and the gap under review stays in view
            self.win.timeline.show_gap(self.state.selected)

    def split_moved(self, *_: object) -> None:
        self.split_touched = True

    def fit_later(self) -> None:
        """Fit everything once the docks have their new sizes (after a resize or a show)."""
        QtCore.QTimer.singleShot(0, self.fit_all)

    def fit_all(self) -> None:
        self.fit_right_column()
        self.fit_timeline()
        self.fit_bottom()

    def fit_bottom(self) -> None:
        """Until the technician moves it, the divider between the 3-D view and the curves at
        BOTTOM_SHARE: the curves keep room for their axes in a narrow window."""
        bottom = self.win.bottom
        if self.bottom_touched:
            return
        total = sum(bottom.sizes())
        if total > 200:
            want = int(BOTTOM_SHARE * total)
            if abs(bottom.sizes()[0] - want) > 2:
                bottom.setSizes([want, total - want])

    def bottom_moved(self, *_: object) -> None:
        self.bottom_touched = True

    def first_start_layout(self) -> None:
        """No saved layout: a window that fits the screen, the right column wide enough for the
        table, the fill panel as tall as it needs and the rest for the gap table (used most)."""
        win = self.win
        screen = win.screen().availableGeometry() if win.screen() is not None else None
        w, h = FIRST_SIZE
        if screen is not None and screen.width() > 200:
            w, h = min(w, screen.width()), min(h, screen.height())
        win.resize(w, h)
        win.resizeDocks([win.fill_dock], [470], QtCore.Qt.Orientation.Horizontal)
        win.resizeDocks(
            [win.fill_dock, win.table_dock], [win.fill_area.sizeHint().height(), 900], QtCore.Qt.Orientation.Vertical
        )
