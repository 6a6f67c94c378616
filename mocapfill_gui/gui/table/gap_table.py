"""The gap table: every gap with its method, quality and state; sortable, filterable by state and subject.

Frames are the file's own numbers (First and Last both inclusive), quality in millimetres. The
cells come from ``models`` (a flat table and the tree of groups above it); the proxy
(``gap_filter``) sorts and filters.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.table.bulk_accept import ShiftWatch
from mocapfill_gui.gui.table.gap_filter import StateFilter
from mocapfill_gui.gui.table.models import (
    COLUMNS,
    GAP_ROLE,
    GROUP_ROLE,
    WIDTHS,
    GapTableModel,
    GroupedModel,
)
from mocapfill_gui.review.session import PENDING, STATES, ReviewSession, State


class GapTablePanel(QtWidgets.QWidget):
    """Table plus the decision buttons; emits requests, the main window executes them."""

    gap_selected = QtCore.Signal(object, bool)  # gap, whether the row stands for its whole group
    accept_requested = QtCore.Signal()
    reject_requested = QtCore.Signal()
    accept_better_requested = QtCore.Signal(float, bool)  # in mm; True: each marker alone (Shift+click)
    subject_changed = QtCore.Signal(object)  # the subject shown, or None for all

    def __init__(self, parent=None):
        super().__init__(parent)
        self.model = GapTableModel(self)
        self.tree = GroupedModel(self.model, self)
        self.proxy = StateFilter(self)
        self.proxy.setSourceModel(self.tree)
        self.view = QtWidgets.QTreeView()
        self.view.setModel(self.proxy)
        self.view.setUniformRowHeights(True)  # thousands of rows lay out without measuring each
        self.view.setSortingEnabled(True)
        self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.SortOrder.AscendingOrder)
        self.view.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setIndentation(12)
        self.view.setExpandsOnDoubleClick(True)
        self.view.header().setStretchLastSection(True)
        self.view.setAlternatingRowColors(True)
        self.view.selectionModel().currentRowChanged.connect(self._current_changed)
        self.filter = QtWidgets.QComboBox()
        self.filter.addItems(["all", "pending (unfilled + candidate)", *STATES])
        self.filter.currentTextChanged.connect(self._filter_changed)
        self.group_box = QtWidgets.QCheckBox("group")
        self.group_box.setChecked(True)
        self.group_box.setToolTip("Show gaps that vanished together (a body part) as one row that expands")
        self.group_box.toggled.connect(self._grouping_changed)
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
        self.threshold.setToolTip("upper end of a fill's error range, in millimetres (kept for next time)")
        self.better_btn = QtWidgets.QPushButton("Accept all better than")
        self.better_btn.setToolTip(
            "Accept every waiting candidate whose error range ends below this value; a group as one unit "
            "(Shift+click: each marker by its own range)"
        )
        self._shift = ShiftWatch(self.better_btn)
        self.better_btn.clicked.connect(
            lambda: self.accept_better_requested.emit(self.threshold.value(), self._shift.held)
        )
        for box in (self.filter, self.subject_box):  # a narrow column: the boxes shrink, their lists do not
            box.setSizeAdjustPolicy(QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            box.setMinimumContentsLength(6)
        top = QtWidgets.QHBoxLayout()
        top.addWidget(QtWidgets.QLabel("Show"))
        top.addWidget(self.filter, 1)
        top.addWidget(self.subject_label)
        top.addWidget(self.subject_box, 1)
        top.addWidget(self.group_box)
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

    @property
    def grouped(self) -> bool:
        return self.tree.grouped

    def row_height(self) -> int:
        return max(1, self.view.sizeHintForRow(0) if self.proxy.rowCount() else self.view.fontMetrics().height() + 4)

    def set_session(self, session: ReviewSession | None, to_mm: float = 1.0) -> None:
        self.model.set_session(session, to_mm)
        self.model.refining = set()
        self.tree.rebuild()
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
            self.view.sortByColumn(COLUMNS.index("Subject"), QtCore.Qt.SortOrder.AscendingOrder)
        else:
            self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.SortOrder.AscendingOrder)
        widths = dict(WIDTHS)
        if session is not None and session.labels:  # long labels (arriere_gauche) are read whole
            fm = self.view.fontMetrics()
            longest = max(fm.horizontalAdvance(lab) for lab in session.labels)
            widths["Marker"] = min(max(WIDTHS["Marker"], longest + 14), 120)
        bold = QtGui.QFont(self.view.font())
        bold.setBold(True)
        group_label = QtGui.QFontMetrics(bold).horizontalAdvance("00 markers") + 6
        # room for the expand arrow, and for a group row's "14 markers"
        widths["Marker"] = max(widths["Marker"], group_label) + self.view.indentation() + 8
        for i, name in enumerate(COLUMNS):  # fixed widths: measuring thousands of rows is slow
            if name in widths:
                self.view.setColumnWidth(i, widths[name])

    def _grouping_changed(self, on: bool) -> None:
        keep = self.current_gap()
        self.tree.set_grouped(on)
        if keep is not None:
            self.select(keep, whole_group=on)

    def set_refining(self, gaps) -> None:
        """Mark the gaps a running fill may still change (shown as "refining…")."""
        old, new = self.model.refining, set(gaps)
        if old == new:
            return
        self.model.refining = new
        self.gaps_changed(list(old ^ new))

    def gaps_changed(self, gaps: list[Gap]) -> None:
        rows = [self.model.rows[g] for g in gaps if g in self.model.rows]
        if self.proxy.states == set(STATES) and self.proxy.subject is None:
            self.model.gaps_changed(gaps)
            self.tree.gaps_changed(rows)
            return
        # a decision can take the current row out of a filtered view: move on to the row that
        # took its place (review order), not to wherever Qt puts the current index
        sm = self.view.selectionModel()
        current = self.view.currentIndex()
        row, parent = (current.row(), current.parent()) if current.isValid() else (-1, QtCore.QModelIndex())
        gap = self.proxy.data(current, GAP_ROLE) if current.isValid() else None
        sm.blockSignals(True)
        try:
            self.model.gaps_changed(gaps)
            self.tree.gaps_changed(rows)
            self.proxy.refilter()
        finally:
            sm.blockSignals(False)
        if gap is None:
            return
        idx = self._proxy_index(gap, whole_group=parent.isValid() is False)
        if not idx.isValid() and self.proxy.rowCount():
            nxt = self.proxy.index(min(row, self.proxy.rowCount() - 1), 0)
            sm.setCurrentIndex(
                nxt,
                QtCore.QItemSelectionModel.SelectionFlag.ClearAndSelect | QtCore.QItemSelectionModel.SelectionFlag.Rows,
            )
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
            whole = len(self.proxy.data(current, GROUP_ROLE) or []) > 1
            self.gap_selected.emit(self.proxy.data(current, GAP_ROLE), whole)

    def current_gap(self) -> Gap | None:
        idx = self.view.currentIndex()
        return self.proxy.data(idx, GAP_ROLE) if idx.isValid() else None

    def selected_gaps(self) -> list[Gap]:
        """Every gap the selected rows stand for (a group row: all its members), in order."""
        out: dict[Gap, None] = {}
        for r in self.view.selectionModel().selectedRows():
            for g in self.proxy.data(r, GROUP_ROLE) or []:
                out[g] = None
        return list(out)

    def selected_row_count(self) -> int:
        return len(self.view.selectionModel().selectedRows())

    def visible_gaps(self) -> list[Gap]:
        """Gaps in table order (as sorted and filtered, groups expanded in place), for next/previous."""
        out: list[Gap] = []
        for r in range(self.proxy.rowCount()):
            idx = self.proxy.index(r, 0)
            out.extend(self.proxy.data(idx, GROUP_ROLE) or [])
        return out

    def step_from(self, gap: Gap | None, delta: int) -> Gap | None:
        """The row ``delta`` top-level rows from ``gap``'s in table order (wrapping), without
        listing every row: N and P stay instant with 20,000 gaps. A group is one step."""
        n = self.proxy.rowCount()
        if n == 0:
            return None
        idx = self._proxy_index(gap, whole_group=True) if gap is not None else QtCore.QModelIndex()
        row = (idx.row() + delta) % n if idx.isValid() else (0 if delta > 0 else n - 1)
        return self.proxy.data(self.proxy.index(row, 0), GAP_ROLE)

    def _proxy_index(self, gap: Gap, whole_group: bool = True):
        if gap not in self.model.rows:
            return QtCore.QModelIndex()
        return self.proxy.mapFromSource(self.tree.tree_index(self.model.rows[gap], 0, whole_group))

    def select_many(self, gaps: list[Gap]) -> None:
        """Select several rows (e.g. every gap of a group) so one fill request covers them."""
        sel = QtCore.QItemSelection()
        for g in gaps:
            idx = self._proxy_index(g, whole_group=False)
            if idx.isValid():
                if idx.parent().isValid():
                    self.view.expand(idx.parent())
                sel.select(idx, idx)
        flags = QtCore.QItemSelectionModel.SelectionFlag.ClearAndSelect | QtCore.QItemSelectionModel.SelectionFlag.Rows
        self.view.selectionModel().select(sel, flags)

    def select(self, gap: Gap | None, whole_group: bool = True) -> None:
        """Make ``gap``'s row current: its group's row, or (``whole_group`` off) its own row
        inside the expanded group."""
        if gap is None:
            return
        idx = self._proxy_index(gap, whole_group)
        if not idx.isValid():
            return
        if idx.parent().isValid():
            self.view.expand(idx.parent())
        sm = self.view.selectionModel()
        sm.blockSignals(True)
        sm.setCurrentIndex(
            idx, QtCore.QItemSelectionModel.SelectionFlag.ClearAndSelect | QtCore.QItemSelectionModel.SelectionFlag.Rows
        )
        sm.blockSignals(False)
        self.view.viewport().update()
        self.view.scrollTo(idx)
