"""The gap table: every gap with its method, quality and state; sortable, filterable by state and subject.

Frames are the file's own numbers (First and Last both inclusive), quality in millimetres.

A flat QAbstractTableModel over the session's gap list holds every cell (rows never move in
it), and a tree model above it shows each group of gaps that vanished together as one row
that expands into its markers, with one quality figure for the group; the proxy sorts and
filters. Thousands of gaps cost nothing until they are on screen.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.style import STATE_COLOURS
from mocapfill_gui.gui.table import range_cell
from mocapfill_gui.gui.table.bulk_accept import ShiftWatch
from mocapfill_gui.gui.table.gap_filter import SORT_ROLE, StateFilter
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
    "Quality": range_cell.HEADER,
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

GAP_ROLE = QtCore.Qt.UserRole + 2
GROUP_ROLE = QtCore.Qt.UserRole + 3  # every gap a row stands for (a group row: all its members)
REFINING = "refining…"
# the roles the models answer; a view asks for about ten per cell on every repaint, so the
# rest are turned away before any work
ROLES = frozenset(
    {
        QtCore.Qt.DisplayRole,
        QtCore.Qt.ToolTipRole,
        QtCore.Qt.ForegroundRole,
        QtCore.Qt.FontRole,
        QtCore.Qt.TextAlignmentRole,
        SORT_ROLE,
        GAP_ROLE,
        GROUP_ROLE,
        range_cell.UPPER_ROLE,
    }
)


class GapTableModel(QtCore.QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.session: ReviewSession | None = None
        self.gaps: list[Gap] = []
        self.rows: dict[Gap, int] = {}
        self.static: dict[str, list] = {}
        self.refining: set[Gap] = set()  # gaps a running fill may still change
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
            return ("⇄ " if e.previous is not None else "") + provenance.short_text(c, e.request)
        return {"Quality": quality, "Method": c.method, "Group": c.group}[name]

    def data(self, index, role=QtCore.Qt.DisplayRole):
        if not index.isValid() or self.session is None or role not in ROLES:
            return None
        return self.cell(index.row(), index.column(), role)

    def _busy_or_noted(self, row: int) -> bool:
        return self.gaps[row] in self.refining or bool(self.session.entries[self.gaps[row]].note)

    def cell(self, row: int, column: int, role):
        name = COLUMNS[column]
        quality = name == "Quality" and role in range_cell.ROLES
        if quality and not (role == QtCore.Qt.ToolTipRole and self._busy_or_noted(row)):
            return range_cell.error_cell(self.session, [self.gaps[row]], self.to_mm, role)
        if role == SORT_ROLE:
            v = self.value(row, name)
            return float("inf") if v is None and name == "Quality" else v
        if role == GAP_ROLE:
            return self.gaps[row]
        if role == GROUP_ROLE:
            return [self.gaps[row]]
        if role == QtCore.Qt.FontRole and name == "State" and self.gaps[row] in self.refining:
            font = QtGui.QFont()
            font.setItalic(True)
            return font
        if role == QtCore.Qt.DisplayRole:
            v = self.value(row, name)
            if name == "Seconds":
                return f"{v:.2f}"
            if name == "State" and self.gaps[row] in self.refining:  # the tooltip says more
                return REFINING if v == State.CANDIDATE else "filling…" if v == State.UNFILLED else v
            if name == "State" and v == State.UNFILLED and self.session.entries[self.gaps[row]].note:
                return "unfilled (!)"
            return v
        if role == QtCore.Qt.ToolTipRole:
            e = self.session.entries[self.gaps[row]]
            if self.gaps[row] in self.refining:
                shown = "its candidate" if e.candidate is not None else "a candidate"
                return f"a fill is running: {shown} may still be replaced by a better one"
            if e.note:
                return f"not filled: {e.note}"
            if name in ("Method", "Settings") and e.candidate is not None:
                tip = f"A: {provenance.describe(e.candidate, self.to_mm, request=e.request)}"
                if e.previous is not None:
                    b = provenance.describe(e.previous, self.to_mm, request=e.previous_request)
                    tip += f"\nB: {b} (B switches)"
                return tip
            return e.candidate.quality_basis if e.candidate is not None and e.candidate.quality_basis else None
        if role == QtCore.Qt.ForegroundRole and name == "State":
            return QtGui.QBrush(QtGui.QColor(*STATE_COLOURS[self.session.state(self.gaps[row])]))
        if role == QtCore.Qt.TextAlignmentRole and name in NUMERIC:
            return int(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
        return None


class GroupedModel(QtCore.QAbstractItemModel):
    """The flat model as a tree: a group of gaps that vanished together is one row whose
    children are its markers; a gap alone is a row without children. Grouping off: all flat.

    Cells of single gaps and children come straight from the flat model; a group row shows
    the span of its members, their common state and method (or "mixed"), and the group's error
    range as one unit (``review.ranges.group_range``).
    """

    def __init__(self, flat: GapTableModel, parent=None):
        super().__init__(parent)
        self.flat = flat
        self.grouped = True
        self.top: list[tuple[int, ...]] = []  # flat rows of each top-level row
        self.where: dict[int, tuple[int, int]] = {}  # flat row -> (top row, child row or -1)

    def rebuild(self) -> None:
        self.beginResetModel()
        s, rows = self.flat.session, self.flat.rows
        if s is None:
            self.top = []
        elif self.grouped:
            self.top = [tuple(rows[g] for g in grp) for grp in s.groups]
        else:
            self.top = [(r,) for r in range(len(self.flat.gaps))]
        self.where = {}
        for t, members in enumerate(self.top):
            if len(members) == 1:
                self.where[members[0]] = (t, -1)
            else:
                for c, r in enumerate(members):
                    self.where[r] = (t, c)
        self.endResetModel()

    def set_grouped(self, on: bool) -> None:
        self.grouped = bool(on)
        self.rebuild()

    # -- structure ---------------------------------------------------------------------
    def index(self, row, column, parent=QtCore.QModelIndex()):
        if not parent.isValid():
            if 0 <= row < len(self.top) and 0 <= column < len(COLUMNS):
                return self.createIndex(row, column, 0)
            return QtCore.QModelIndex()
        if parent.internalId() == 0 and len(self.top[parent.row()]) > 1 and 0 <= row < len(self.top[parent.row()]):
            return self.createIndex(row, column, parent.row() + 1)
        return QtCore.QModelIndex()

    def parent(self, index=QtCore.QModelIndex()):  # type: ignore[override]
        if not index.isValid() or index.internalId() == 0:
            return QtCore.QModelIndex()
        return self.createIndex(index.internalId() - 1, 0, 0)

    def rowCount(self, parent=QtCore.QModelIndex()) -> int:
        if not parent.isValid():
            return len(self.top)
        if parent.internalId() == 0 and parent.column() == 0:
            members = self.top[parent.row()]
            return len(members) if len(members) > 1 else 0
        return 0

    def columnCount(self, parent=QtCore.QModelIndex()) -> int:
        return len(COLUMNS)

    def headerData(self, section, orientation, role=QtCore.Qt.DisplayRole):
        return self.flat.headerData(section, orientation, role)

    def flat_rows(self, index) -> tuple[int, ...]:
        """Flat rows a tree index stands for (a group row: all its members)."""
        if not index.isValid():
            return ()
        if index.internalId() == 0:
            return self.top[index.row()]
        return (self.top[index.internalId() - 1][index.row()],)

    def tree_index(self, flat_row: int, column: int = 0, whole_group: bool = False):
        t, c = self.where.get(flat_row, (-1, -1))
        if t < 0:
            return QtCore.QModelIndex()
        if c < 0 or whole_group:
            return self.index(t, column)
        return self.index(c, column, self.index(t, 0))

    # -- cells -------------------------------------------------------------------------
    def data(self, index, role=QtCore.Qt.DisplayRole):
        if role not in ROLES or self.flat.session is None:
            return None
        rows = self.flat_rows(index)
        if not rows:
            return None
        if len(rows) == 1 and (index.internalId() != 0 or len(self.top[index.row()]) == 1):
            return self.flat.cell(rows[0], index.column(), role)
        return self._group_data(rows, COLUMNS[index.column()], role)

    def _group_data(self, rows: tuple[int, ...], name: str, role):
        fm, s = self.flat, self.flat.session
        gaps = [fm.gaps[r] for r in rows]
        if role == GAP_ROLE:
            return gaps[0]
        if role == GROUP_ROLE:
            return gaps
        if name == "Quality" and role in range_cell.ROLES:
            return range_cell.error_cell(s, gaps, fm.to_mm, role)
        if role in (QtCore.Qt.DisplayRole, SORT_ROLE):
            v = self._group_value(rows, gaps, name)
            if role == SORT_ROLE:
                return v
            if name == "Seconds":
                return f"{v:.2f}"
            if name == "State" and any(g in fm.refining for g in gaps):
                return REFINING if v in (State.CANDIDATE, "mixed") else "filling…"
            return v
        if role == QtCore.Qt.ToolTipRole:
            labels = ", ".join(s.label(g) for g in gaps)
            return (
                f"{len(gaps)} gaps that vanished together: {labels}. Quality: the group's error range as one "
                "unit. F fills, A accepts, R rejects the whole group; with Shift, only the selected marker."
            )
        if role == QtCore.Qt.ForegroundRole and name == "State":
            states = {s.state(g) for g in gaps}
            return QtGui.QBrush(QtGui.QColor(*STATE_COLOURS[states.pop()])) if len(states) == 1 else None
        if role == QtCore.Qt.FontRole and name == "Marker":
            font = QtGui.QFont()
            font.setBold(True)
            return font
        if role == QtCore.Qt.TextAlignmentRole and name in NUMERIC:
            return int(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
        return None

    def _group_value(self, rows, gaps: list[Gap], name: str):
        fm, s = self.flat, self.flat.session
        if name == "Marker":
            return f"{len(gaps)} markers"
        if name == "First":
            return s.first_frame + min(g.start for g in gaps)
        if name == "Last":
            return s.first_frame + max(g.stop for g in gaps) - 1
        if name in ("Frames", "Seconds"):
            span = max(g.stop for g in gaps) - min(g.start for g in gaps)
            return span if name == "Frames" else span / s.rate
        values = {fm.value(r, name) for r in rows}
        if len(values) == 1:
            return values.pop()
        if name == "State":
            return "mixed"
        return "mixed" if name == "Method" else ""

    def gaps_changed(self, flat_rows: list[int]) -> None:
        tops = sorted({self.where[r][0] for r in flat_rows if r in self.where})
        if not tops:
            return
        last = len(COLUMNS) - 1
        self.dataChanged.emit(self.index(tops[0], 0), self.index(tops[-1], last))
        for t in tops:
            if len(self.top[t]) > 1:
                parent = self.index(t, 0)
                self.dataChanged.emit(self.index(0, 0, parent), self.index(len(self.top[t]) - 1, last, parent))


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
        self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.AscendingOrder)
        self.view.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectRows)
        self.view.setSelectionMode(QtWidgets.QAbstractItemView.ExtendedSelection)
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
            box.setSizeAdjustPolicy(QtWidgets.QComboBox.AdjustToMinimumContentsLengthWithIcon)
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
            self.view.sortByColumn(COLUMNS.index("Subject"), QtCore.Qt.AscendingOrder)
        else:
            self.view.sortByColumn(COLUMNS.index("First"), QtCore.Qt.AscendingOrder)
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
        out = []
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
        flags = QtCore.QItemSelectionModel.ClearAndSelect | QtCore.QItemSelectionModel.Rows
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
        sm.setCurrentIndex(idx, QtCore.QItemSelectionModel.ClearAndSelect | QtCore.QItemSelectionModel.Rows)
        sm.blockSignals(False)
        self.view.viewport().update()
        self.view.scrollTo(idx)
