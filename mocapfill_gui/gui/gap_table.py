"""The gap table: every gap with its method, quality and state; sortable, filterable by state and subject.

Frames are the file's own numbers (First and Last both inclusive), quality in millimetres.

A QAbstractTableModel over the session's gap list (rows never move in the source model; the
proxy sorts and filters), so thousands of gaps cost nothing until they are on screen.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.timeline import STATE_COLOURS
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import PENDING, STATES, ReviewSession, State

# First and Last are the file's own frame numbers, both inclusive, as the CLI prints them
COLUMNS = ["Marker", "First", "Last", "Frames", "State", "Quality", "Method", "Seconds", "Group", "Subject", "Settings"]
NUMERIC = {"First", "Last", "Frames", "Quality", "Seconds"}
HEADER_TIPS = {
    "Subject": "the actor the marker belongs to",
    "First": "first missing frame, numbered as in the file (and in Nexus or QTM)",
    "Last": "last missing frame, inclusive, numbered as in the file",
    "Frames": "length of the gap in frames (Last - First + 1)",
    "Quality": "estimated RMS error of the fill in mm (lower is better); hover a row for its basis",
    "Method": "fill method; 'auto:x' means auto chose x by a local test",
    "Group": "gaps filled together in one solve",
    "Settings": "what made the candidate (k and pose/motion/smoothness weights, donors); "
    "⇄: a second candidate is kept to compare (B switches)",
}
WIDTHS = {
    "Marker": 72,
    "Subject": 64,
    "First": 50,
    "Last": 50,
    "Frames": 50,
    "State": 76,
    "Method": 84,
    "Quality": 56,
    "Seconds": 56,
}
SORT_ROLE = QtCore.Qt.UserRole + 1
GAP_ROLE = QtCore.Qt.UserRole + 2


class GapTableModel(QtCore.QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.session: ReviewSession | None = None
        self.gaps: list[Gap] = []
        self.rows: dict[Gap, int] = {}
        self.static: dict[str, list] = {}
        self.to_mm = 1.0  # the take's length unit in mm: quality is shown in mm

    def set_session(self, session: ReviewSession | None, to_mm: float = 1.0) -> None:
        self.beginResetModel()
        self.session = session
        self.to_mm = float(to_mm)
        self.gaps = list(session.gaps) if session else []
        self.rows = {g: i for i, g in enumerate(self.gaps)}
        # columns that never change, by row: sorting 20,000 gaps asks for them ~500,000 times
        rate = session.rate if session else 1.0
        first = session.first_frame if session else 0
        self.static = {
            "Marker": [session.label(g) for g in self.gaps] if session else [],
            "Subject": [session.subject(g) for g in self.gaps] if session else [],
            "First": [first + g.start for g in self.gaps],
            "Last": [first + g.stop - 1 for g in self.gaps],
            "Frames": [g.frames for g in self.gaps],
            "Seconds": [g.frames / rate for g in self.gaps],
        }
        self.endResetModel()

    def gaps_changed(self, gaps: list[Gap]) -> None:
        rows = sorted(self.rows[g] for g in gaps if g in self.rows)
        if rows:
            self.dataChanged.emit(self.index(rows[0], 0), self.index(rows[-1], len(COLUMNS) - 1))

    def rowCount(self, parent=QtCore.QModelIndex()) -> int:
        return 0 if parent.isValid() else len(self.gaps)

    def columnCount(self, parent=QtCore.QModelIndex()) -> int:
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section, orientation, role=QtCore.Qt.DisplayRole):
        if orientation == QtCore.Qt.Horizontal and role == QtCore.Qt.DisplayRole:
            return COLUMNS[section]
        if orientation == QtCore.Qt.Horizontal and role == QtCore.Qt.ToolTipRole:
            return HEADER_TIPS.get(COLUMNS[section])
        return None

    def value(self, row: int, name: str):
        """One cell's plain value (number, text or None)."""
        fixed = self.static.get(name)
        if fixed is not None:
            return fixed[row]
        e = self.session.entries[self.gaps[row]]
        if name == "State":
            return e.state
        c = e.candidate
        if c is None:
            return None if name == "Quality" else ""
        quality = None if c.quality is None else c.quality * self.to_mm
        if name == "Settings":
            return ("⇄ " if e.previous is not None else "") + provenance.short_text(c)
        return {"Quality": quality, "Method": c.method, "Group": c.group}[name]

    def data(self, index, role=QtCore.Qt.DisplayRole):
        if not index.isValid() or self.session is None:
            return None
        row, name = index.row(), COLUMNS[index.column()]
        if role == SORT_ROLE:
            v = self.value(row, name)
            return float("inf") if v is None and name == "Quality" else v
        if role == GAP_ROLE:
            return self.gaps[row]
        if role == QtCore.Qt.DisplayRole:
            v = self.value(row, name)
            if name == "Seconds":
                return f"{v:.2f}"
            if name == "Quality":
                return "" if v is None else f"{v:.1f}"
            if name == "State" and v == State.UNFILLED and self.session.entries[self.gaps[row]].note:
                return "unfilled (!)"
            return v
        if role == QtCore.Qt.ToolTipRole:
            e = self.session.entries[self.gaps[row]]
            if e.note:
                return f"not filled: {e.note}"
            if name in ("Method", "Settings") and e.candidate is not None:
                tip = f"A: {provenance.describe(e.candidate, self.to_mm)}"
                if e.previous is not None:
                    tip += f"\nB: {provenance.describe(e.previous, self.to_mm)} (B switches)"
                return tip
            return e.candidate.quality_basis if e.candidate is not None and e.candidate.quality_basis else None
        if role == QtCore.Qt.ForegroundRole and name == "State":
            return QtGui.QBrush(QtGui.QColor(*STATE_COLOURS[self.session.state(self.gaps[row])]))
        if role == QtCore.Qt.TextAlignmentRole and name in NUMERIC:
            return int(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
        return None


class StateFilter(QtCore.QSortFilterProxyModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.states: set[str] = set(STATES)
        self.subject: str | None = None  # show only this actor's gaps
        self.setSortRole(SORT_ROLE)

    def set_states(self, states) -> None:
        self.refilter(lambda: setattr(self, "states", set(states)))

    def refilter(self, change=None) -> None:
        """Re-run the filter (after the states shown or a gap's state changed)."""
        self.beginFilterChange()
        if change is not None:
            change()
        self.endFilterChange(QtCore.QSortFilterProxyModel.Direction.Rows)

    def filterAcceptsRow(self, row, parent) -> bool:
        m = self.sourceModel()
        if m.session is None:
            return False
        g = m.gaps[row]
        return m.session.state(g) in self.states and (self.subject is None or m.session.subject(g) == self.subject)


class GapTablePanel(QtWidgets.QWidget):
    """Table plus the decision buttons; emits requests, the main window executes them."""

    gap_selected = QtCore.Signal(object)
    accept_requested = QtCore.Signal()
    reject_requested = QtCore.Signal()
    accept_better_requested = QtCore.Signal(float)  # in mm
    subject_changed = QtCore.Signal(object)  # the subject shown, or None for all

    def __init__(self, parent=None):
        super().__init__(parent)
        self.model = GapTableModel(self)
        self.proxy = StateFilter(self)
        self.proxy.setSourceModel(self.model)
        self.view = QtWidgets.QTableView()
        self.view.setModel(self.proxy)
        self.view.setSortingEnabled(True)
        self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.AscendingOrder)
        self.view.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectRows)
        self.view.verticalHeader().setVisible(False)
        self.view.verticalHeader().setDefaultSectionSize(20)
        self.view.horizontalHeader().setStretchLastSection(True)
        self.view.setAlternatingRowColors(True)
        self.view.selectionModel().currentRowChanged.connect(self._current_changed)
        self.filter = QtWidgets.QComboBox()
        self.filter.addItems(["all", "pending (unfilled + candidate)", *STATES])
        self.filter.currentTextChanged.connect(self._filter_changed)
        self.subject_box = QtWidgets.QComboBox()
        self.subject_box.setToolTip("show one actor's gaps (in the table and the timeline)")
        self.subject_box.currentIndexChanged.connect(self._subject_changed)
        self.subject_label = QtWidgets.QLabel("Subject")
        self.accept_btn = QtWidgets.QPushButton("Accept (A)")
        self.reject_btn = QtWidgets.QPushButton("Reject (R)")
        self.accept_btn.clicked.connect(self.accept_requested)
        self.reject_btn.clicked.connect(self.reject_requested)
        self.threshold = QtWidgets.QDoubleSpinBox()
        self.threshold.setRange(0.0, 1000.0)  # mm, whatever the take's units
        self.threshold.setDecimals(1)
        self.threshold.setValue(5.0)
        self.threshold.setSuffix(" mm")
        self.threshold.setToolTip("estimated RMS error in millimetres")
        self.better_btn = QtWidgets.QPushButton("Accept all better than")
        self.better_btn.setToolTip("Accept every waiting candidate whose estimated error is below this value")
        self.better_btn.clicked.connect(lambda: self.accept_better_requested.emit(self.threshold.value()))
        top = QtWidgets.QHBoxLayout()
        top.addWidget(QtWidgets.QLabel("Show"))
        top.addWidget(self.filter, 1)
        top.addWidget(self.subject_label)
        top.addWidget(self.subject_box, 1)
        buttons = QtWidgets.QHBoxLayout()
        for w in (self.accept_btn, self.reject_btn):
            buttons.addWidget(w)
        buttons.addStretch(1)
        buttons.addWidget(self.better_btn)
        buttons.addWidget(self.threshold)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(top)
        lay.addWidget(self.view, 1)
        lay.addLayout(buttons)

    def set_session(self, session: ReviewSession | None, to_mm: float = 1.0) -> None:
        self.model.set_session(session, to_mm)
        subjects = list(dict.fromkeys(s for s in (session.subjects if session else []) if s))
        several = len(subjects) > 1
        self.subject_box.blockSignals(True)
        self.subject_box.clear()
        self.subject_box.addItem("all", None)
        for name in subjects:
            self.subject_box.addItem(name, name)
        self.subject_box.blockSignals(False)
        self.proxy.refilter(lambda: setattr(self.proxy, "subject", None))
        for w in (self.subject_box, self.subject_label):
            w.setVisible(several)
        self.view.setColumnHidden(COLUMNS.index("Subject"), not several)
        if several:  # rows grouped by actor, then in file order
            self.view.sortByColumn(COLUMNS.index("Subject"), QtCore.Qt.AscendingOrder)
        else:
            self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.AscendingOrder)
        widths = dict(WIDTHS)
        if session is not None and session.labels:  # long labels (arriere_gauche) are read whole
            fm = self.view.fontMetrics()
            longest = max(fm.horizontalAdvance(lab) for lab in session.labels)
            widths["Marker"] = min(max(WIDTHS["Marker"], longest + 14), 120)
        for i, name in enumerate(COLUMNS):  # fixed widths: measuring thousands of rows is slow
            if name in widths:
                self.view.setColumnWidth(i, widths[name])

    def gaps_changed(self, gaps: list[Gap]) -> None:
        if self.proxy.states == set(STATES) and self.proxy.subject is None:
            self.model.gaps_changed(gaps)
            return
        # a decision can take the current row out of a filtered view: move on to the row that
        # took its place (review order), not to wherever Qt puts the current index
        sm = self.view.selectionModel()
        current = self.view.currentIndex()
        row, gap = (current.row(), self.proxy.data(current, GAP_ROLE)) if current.isValid() else (-1, None)
        sm.blockSignals(True)
        try:
            self.model.gaps_changed(gaps)  # the proxy filters again as the data changes
            self.proxy.refilter()
        finally:
            sm.blockSignals(False)
        if gap is None:
            return
        idx = self.proxy.mapFromSource(self.model.index(self.model.rows[gap], 0))
        if not idx.isValid() and self.proxy.rowCount():
            nxt = self.proxy.index(min(row, self.proxy.rowCount() - 1), 0)
            sm.setCurrentIndex(nxt, QtCore.QItemSelectionModel.ClearAndSelect | QtCore.QItemSelectionModel.Rows)
        self.view.viewport().update()

    def _filter_changed(self, text: str) -> None:
        if text == "all":
            self.proxy.set_states(STATES)
        elif text.startswith("pending"):
            self.proxy.set_states(PENDING)
        else:
            self.proxy.set_states((State(text),))

    def set_subject(self, subject: str | None) -> None:
        i = self.subject_box.findData(subject) if subject is not None else 0
        self.subject_box.setCurrentIndex(max(i, 0))

    def _subject_changed(self, _index: int) -> None:
        subject = self.subject_box.currentData()
        self.proxy.refilter(lambda: setattr(self.proxy, "subject", subject))
        self.subject_changed.emit(subject)

    def _current_changed(self, current, _previous) -> None:
        if current.isValid():
            self.gap_selected.emit(self.proxy.data(current, GAP_ROLE))

    def selected_gaps(self) -> list[Gap]:
        rows = self.view.selectionModel().selectedRows()
        return [self.proxy.data(r, GAP_ROLE) for r in rows]

    def visible_gaps(self) -> list[Gap]:
        """Gaps in table order (as sorted and filtered), for next/previous."""
        return [self.proxy.data(self.proxy.index(r, 0), GAP_ROLE) for r in range(self.proxy.rowCount())]

    def step_from(self, gap: Gap | None, delta: int) -> Gap | None:
        """The gap ``delta`` rows from ``gap`` in table order (wrapping), without listing
        every row: N and P stay instant with 20,000 gaps."""
        n = self.proxy.rowCount()
        if n == 0:
            return None
        idx = (
            self.proxy.mapFromSource(self.model.index(self.model.rows[gap], 0))
            if gap in self.model.rows
            else QtCore.QModelIndex()
        )
        row = (idx.row() + delta) % n if idx.isValid() else (0 if delta > 0 else n - 1)
        return self.proxy.data(self.proxy.index(row, 0), GAP_ROLE)

    def select_many(self, gaps: list[Gap]) -> None:
        """Select several rows (e.g. every gap of a group) so one fill request covers them."""
        sel = QtCore.QItemSelection()
        for g in gaps:
            if g in self.model.rows:
                idx = self.proxy.mapFromSource(self.model.index(self.model.rows[g], 0))
                if idx.isValid():
                    sel.select(idx, idx)
        flags = QtCore.QItemSelectionModel.ClearAndSelect | QtCore.QItemSelectionModel.Rows
        self.view.selectionModel().select(sel, flags)

    def select(self, gap: Gap | None) -> None:
        if gap is None or gap not in self.model.rows:
            return
        src = self.model.index(self.model.rows[gap], 0)
        idx = self.proxy.mapFromSource(src)
        if not idx.isValid():
            return
        sm = self.view.selectionModel()
        sm.blockSignals(True)
        sm.setCurrentIndex(idx, QtCore.QItemSelectionModel.ClearAndSelect | QtCore.QItemSelectionModel.Rows)
        sm.blockSignals(False)
        self.view.viewport().update()
        self.view.scrollTo(idx)
