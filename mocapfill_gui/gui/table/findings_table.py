"""The findings table: the check's swaps, spikes and fragments and the hand cuts, beside the gap table.

One row per finding, coloured by its review state as the gaps are, its kind marked by the glyph
the timeline draws for it; the tooltip is the finding's basis in words. Like the gap table, the
panel only emits requests (accept, reject, reopen, before/after); the main window executes them.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.engine import Finding, FindingKind
from mocapfill_gui.gui.style import FINDING_COLOUR, FINDING_GLYPHS, STATE_COLOURS
from mocapfill_gui.review.session import ReviewSession, State
from mocapfill_gui.review.states import CANDIDATE

COLUMNS = ["", "Kind", "Markers", "Frames", "Fix", "Confidence", "State"]
KIND_NAMES = {FindingKind.SWAP: "swap", FindingKind.SPIKE: "spike", FindingKind.FRAGMENT: "fragment",
              FindingKind.HAND_CUT: "hand cut"}  # fmt: skip
STATE_WORDS = {CANDIDATE: "waiting", State.ACCEPTED: "accepted", State.REJECTED: "rejected"}
KEY_ROLE = QtCore.Qt.ItemDataRole.UserRole + 1


class FindingsModel(QtCore.QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.session: ReviewSession | None = None
        self.keys: list[str] = []

    def set_session(self, session: ReviewSession | None) -> None:
        self.beginResetModel()
        self.session = session
        self.keys = session.findings.keys if session is not None else []
        self.endResetModel()

    def refresh(self) -> None:
        """After findings came, went or were decided: rows follow the session."""
        keys = self.session.findings.keys if self.session is not None else []
        if keys != self.keys:
            self.set_session(self.session)
            return
        if keys:
            self.dataChanged.emit(self.index(0, 0), self.index(len(keys) - 1, len(COLUMNS) - 1))

    def rowCount(self, parent=QtCore.QModelIndex()) -> int:
        return 0 if parent.isValid() else len(self.keys)

    def columnCount(self, parent=QtCore.QModelIndex()) -> int:
        return len(COLUMNS)

    def headerData(self, section, orientation, role=QtCore.Qt.ItemDataRole.DisplayRole):
        if orientation == QtCore.Qt.Orientation.Horizontal and role == QtCore.Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        return None

    def finding(self, row: int) -> Finding:
        assert self.session is not None
        return self.session.findings.entry(self.keys[row]).finding

    def state(self, row: int) -> State:
        assert self.session is not None
        return self.session.findings.entry(self.keys[row]).state

    def data(self, index, role=QtCore.Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or self.session is None:
            return None
        f, state, name = self.finding(index.row()), self.state(index.row()), COLUMNS[index.column()]
        if role == KEY_ROLE:
            return f.key
        if role == QtCore.Qt.ItemDataRole.ToolTipRole:
            return f.basis
        if role == QtCore.Qt.ItemDataRole.ForegroundRole and name in ("", "State"):
            return QtGui.QBrush(QtGui.QColor(*(FINDING_COLOUR if name == "" else STATE_COLOURS[state])))
        if role == QtCore.Qt.ItemDataRole.DisplayRole:
            s = self.session
            if name == "":
                return FINDING_GLYPHS[f.kind][1]
            if name == "Kind":
                return KIND_NAMES[f.kind]
            if name == "Markers":
                return " ".join(s.labels[m] for m in f.markers)
            if name == "Frames":
                return f"{s.first_frame + f.start}..{s.first_frame + f.stop - 1}"
            if name == "Fix":
                return f.fix
            if name == "Confidence":
                return f"{f.confidence:.2f}"
            if name == "State":
                return STATE_WORDS[state]
        return None


class FindingsPanel(QtWidgets.QWidget):
    """Findings table plus their decision buttons and the 3-D before/after switch."""

    finding_selected = QtCore.Signal(str)  # key
    accept_requested = QtCore.Signal()
    reject_requested = QtCore.Signal()
    reopen_requested = QtCore.Signal()
    before_toggled = QtCore.Signal(bool)  # show the selected finding's markers as recorded (True) or fixed

    def __init__(self, parent=None):
        super().__init__(parent)
        self.model = FindingsModel(self)
        self.view = QtWidgets.QTableView()
        self.view.setModel(self.model)
        self.view.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.verticalHeader().hide()
        self.view.horizontalHeader().setStretchLastSection(True)
        self.view.setAlternatingRowColors(True)
        self.view.setWordWrap(False)
        self.view.selectionModel().currentRowChanged.connect(self._current_changed)
        self.note = QtWidgets.QLabel("")
        self.note.setWordWrap(True)
        self.accept_btn = QtWidgets.QPushButton("Accept fix")
        self.reject_btn = QtWidgets.QPushButton("Reject")
        self.reopen_btn = QtWidgets.QPushButton("Reopen")
        self.before = QtWidgets.QCheckBox("as recorded")
        self.before.setToolTip(
            "Show the selected finding's markers as the file recorded them (before the fix) in the 3-D view "
            "and the curves; off: with the fix applied (after)"
        )
        self.accept_btn.clicked.connect(self.accept_requested)
        self.reject_btn.clicked.connect(self.reject_requested)
        self.reopen_btn.clicked.connect(self.reopen_requested)
        self.before.toggled.connect(self.before_toggled)
        buttons = QtWidgets.QHBoxLayout()
        for w in (self.accept_btn, self.reject_btn, self.reopen_btn):
            buttons.addWidget(w)
        buttons.addStretch(1)
        buttons.addWidget(self.before)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.note)
        lay.addWidget(self.view, 1)
        lay.addLayout(buttons)
        self.set_session(None)

    def set_session(self, session: ReviewSession | None) -> None:
        self.model.set_session(session)
        self._say()

    def set_checking(self, text: str) -> None:
        self.note.setText(text)

    def refresh(self) -> None:
        keep = self.selected_keys()
        self.model.refresh()
        self.select_many(keep)
        self._say()

    def _say(self) -> None:
        s = self.model.session
        if s is None:
            self.note.setText("")
        elif not len(s.findings):
            checked = s.findings.checked
            self.note.setText("no swaps, spikes or unlabelled fragments found" if checked else "not checked yet")
        else:
            c = s.findings.counts()
            self.note.setText(
                f"{len(s.findings)} findings: {c[CANDIDATE]} waiting, {c[State.ACCEPTED]} accepted, "
                f"{c[State.REJECTED]} rejected. Hover a row for its evidence; Ctrl+drag on the timeline and "
                "Edit > Cut stretch marks samples bad by hand."
            )

    def _current_changed(self, current, _previous) -> None:
        if current.isValid():
            self.finding_selected.emit(self.model.keys[current.row()])

    def selected_keys(self) -> list[str]:
        rows = sorted({i.row() for i in self.view.selectionModel().selectedRows()})
        return [self.model.keys[r] for r in rows if r < len(self.model.keys)]

    def current_key(self) -> str | None:
        i = self.view.currentIndex()
        return self.model.keys[i.row()] if i.isValid() and i.row() < len(self.model.keys) else None

    def select(self, key: str) -> None:
        """Make ``key``'s row the current one (and the selection), which tells the window."""
        if key in self.model.keys:
            self.view.setCurrentIndex(self.model.index(self.model.keys.index(key), 0))
            self.view.selectRow(self.model.keys.index(key))

    def select_many(self, keys: list[str]) -> None:
        sm = self.view.selectionModel()
        sm.blockSignals(True)
        sm.clearSelection()
        flags = QtCore.QItemSelectionModel.SelectionFlag.Select | QtCore.QItemSelectionModel.SelectionFlag.Rows
        for k in keys:
            if k in self.model.keys:
                sm.select(self.model.index(self.model.keys.index(k), 0), flags)
        sm.blockSignals(False)
        self.view.viewport().update()
