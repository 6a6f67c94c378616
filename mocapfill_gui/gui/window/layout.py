"""The window's layout: the review stage first (the 3-D view and the curves take at least half
a 1600 x 1000 window), a right-hand column whose Fill dock keeps the fill's buttons, progress,
Cancel and the candidate box in view while its settings scroll, and docks that give extra
height to the gap table when the window grows again (no empty band between them).

At 1024 x 700 Fill, the bar, Cancel and the A/B box stay in view, the settings scroll (the
wheel over a control scrolls them too: ``wheel_guard``), and the gap table keeps at least
``MIN_TABLE_ROWS`` rows. The dividers and docks a technician sets are kept per screen size
(``screen_key``): a laptop's layout and the studio monitor's do not overwrite each other.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui.panels.wheel_guard import WheelGuard
from mocapfill_gui.gui.table import columns as table_columns
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.shell import Shell

FIRST_SIZE = (1500, 920)
FRAME_ALLOWANCE = (16, 48)  # a window manager's frame and title bar, kept off the screen's edges
MIN_TABLE_ROWS = 8
RIGHT_DOCK_SHARE = 0.31  # at most this much of the window's width for the right-hand docks
NARROW = 1280  # below this window width, the right-hand docks get up to NARROW_SHARE (the table's columns)
NARROW_SHARE = 0.42
BOTTOM_SHARE = 0.5  # of the bottom row for the 3-D view; the rest for the curves
TIMELINE_SHARE = (0.17, 0.19)  # of the central area's height, until the technician sets it: the stage below
TIMELINE_MIN_PX = 150  # the timeline keeps this much (a dozen rows; it scrolls the rest)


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
        return QtCore.QSize(inner + self.verticalScrollBar().sizeHint().width() + 2, 60)


class WindowLayout(Part):
    def __init__(self, win: Shell) -> None:
        super().__init__(win)
        self.restored = False  # the window's docks came from the saved settings
        self.split_touched = False  # the technician moved the timeline's divider (or it was restored)
        self.bottom_touched = False  # the same for the divider between the 3-D view and the curves

    def fill_dock_area(self) -> FillDockArea:
        """The Fill dock's content (``win.fill_column``): the fill's buttons, bar and Cancel, then
        the candidate box, both always in view, then the fill panel's settings, scrolling when
        the window is short. Returns the scrolling part."""
        win = self.win
        policy = QtWidgets.QSizePolicy.Policy
        area = FillDockArea()
        area.setWidget(win.fill_panel)
        win.fill_panel.installEventFilter(area)
        area.content_changed.connect(lambda: QtCore.QTimer.singleShot(0, self.fit_right_column))
        area.setWidgetResizable(True)
        area.setFrameShape(QtWidgets.QFrame.Shape.NoFrame)
        area.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        # as tall as its content and no taller: extra height goes to the gap table
        area.setSizePolicy(policy.Preferred, policy.Maximum)
        self.wheel = WheelGuard(area)
        self.wheel.watch(win.fill_panel)
        column = QtWidgets.QWidget()
        lay = QtWidgets.QVBoxLayout(column)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        lay.addWidget(win.fill_panel.action_bar)
        win.candidate_box.setSizePolicy(policy.Preferred, policy.Fixed)  # one height: nothing below jumps
        lay.addWidget(win.candidate_box)
        lay.addWidget(area, 1)
        column.setSizePolicy(policy.Preferred, policy.Maximum)
        win.fill_column = column
        win.table.setMinimumHeight(self._table_min_height())
        return area

    def fill_column_height(self) -> int:
        """What the Fill dock's content needs: the fixed part and the settings unscrolled."""
        win = self.win
        fixed = win.fill_panel.action_bar.sizeHint().height() + win.candidate_box.sizeHint().height()
        lay = win.fill_column.layout()
        return fixed + win.fill_area.sizeHint().height() + 2 * (lay.spacing() if lay is not None else 0)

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

    def _columns(self) -> tuple[list[str], int]:
        """The open take's labels and its last frame number, which the columns are sized for."""
        session, take = self.state.session, self.state.take
        labels = session.labels if session is not None else []
        last = take.frame_number(take.n_frames - 1) if take is not None and take.n_frames else 99999
        return labels, last

    def fit_table(self) -> None:
        """Column widths from the font; a first start makes the dock wide enough for them."""
        win = self.win
        labels, last = self._columns()
        need = table_columns.fit(win.table.view, labels, last_frame=last)
        if not self.restored:
            share = NARROW_SHARE if win.width() < NARROW else RIGHT_DOCK_SHARE
            width = int(min(max(need, 420), share * win.width()))
            win.resizeDocks([win.table_dock], [width], QtCore.Qt.Orientation.Horizontal)
        QtCore.QTimer.singleShot(0, self.fit_columns)

    def fit_columns(self) -> None:
        """Compact columns where the full ones would hide State, Quality or Method behind a
        scroll (a narrow window or dock), full ones again where they fit."""
        view = self.win.table.view
        labels, last = self._columns()
        room = view.width()
        if room < 100:
            return
        step = table_columns.compact_step(view, labels, room, last)
        if step != getattr(view, "compact_columns", None) or step == table_columns.COMPACT_STEPS:
            table_columns.fit(view, labels, room, last)  # the last step follows the room pixel by pixel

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
        chrome = fill.height() - win.fill_column.height()  # the dock's title bar
        fixed = win.fill_panel.action_bar.sizeHint().height() + win.candidate_box.sizeHint().height()
        want = min(self.fill_column_height() + chrome, total - win.table.minimumHeight() - chrome)
        want = max(want, fixed + 60 + chrome)  # Fill, Cancel and the A/B box, and two rows of settings, always
        if abs(fill.height() - want) > 2:
            win.resizeDocks([fill, table], [want, total - want], QtCore.Qt.Orientation.Vertical)

    def fit_timeline(self) -> None:
        """Until the technician moves the divider (or a saved layout says where it goes), the
        timeline gets the height that labels every marker row, within TIMELINE_SHARE of the
        central area, and at least TIMELINE_MIN_PX (it scrolls its rows); the 3-D view and the
        curves, the stage of the review, get the rest."""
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
        want = int(min(max(want, TIMELINE_MIN_PX), total - 200))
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
        self.fit_columns()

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
        """No saved layout for this screen: a window that fits it with its frame and title bar
        (the status bar stays on the screen), the right column wide enough for the table, the
        fill panel as tall as it needs and the rest for the gap table (used most)."""
        win = self.win
        screen = win.screen().availableGeometry() if win.screen() is not None else None
        w, h = FIRST_SIZE
        if screen is not None and screen.width() > 200:
            w = min(w, screen.width() - FRAME_ALLOWANCE[0])
            h = min(h, screen.height() - FRAME_ALLOWANCE[1])
            win.move(screen.left() + max((screen.width() - w - FRAME_ALLOWANCE[0]) // 2, 0), screen.top())
        win.resize(w, h)
        win.resizeDocks([win.fill_dock], [420], QtCore.Qt.Orientation.Horizontal)
        win.resizeDocks(
            [win.fill_dock, win.table_dock], [self.fill_column_height(), 900], QtCore.Qt.Orientation.Vertical
        )

    def screen_key(self) -> str:
        """The size of the screen the window is on ("1600x1000"): layouts are kept per size."""
        screen = self.win.screen()
        if screen is None:
            return "default"
        size = screen.availableGeometry().size()
        return f"{size.width()}x{size.height()}"
