"""The gap table's models: a flat table of every gap's cells and the tree above it that shows
each group of gaps that vanished together as one row.

A flat QAbstractTableModel over the session's gap list holds every cell (rows never move in
it), and a tree model above it shows each group as one row that expands into its markers,
with one quality figure for the group. Thousands of gaps cost nothing until they are on screen.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.style import STATE_COLOURS
from mocapfill_gui.gui.table import range_cell
from mocapfill_gui.gui.table.roles import GAP_ROLE, GROUP_ROLE, SORT_ROLE, UPPER_ROLE
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import ReviewSession, State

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

REFINING = "refining…"
# the roles the models answer; a view asks for about ten per cell on every repaint, so the
# rest are turned away before any work
ROLES = frozenset(
    {
        QtCore.Qt.ItemDataRole.DisplayRole,
        QtCore.Qt.ItemDataRole.ToolTipRole,
        QtCore.Qt.ItemDataRole.ForegroundRole,
        QtCore.Qt.ItemDataRole.FontRole,
        QtCore.Qt.ItemDataRole.TextAlignmentRole,
        SORT_ROLE,
        GAP_ROLE,
        GROUP_ROLE,
        UPPER_ROLE,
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

    @property
    def shown(self) -> ReviewSession:
        """The session the rows show (rows exist only while one is set)."""
        if self.session is None:
            raise RuntimeError("the gap table shows no session")
        return self.session

    def gaps_changed(self, gaps: list[Gap]) -> None:
        rows = sorted(self.rows[g] for g in gaps if g in self.rows)
        if rows:
            self.dataChanged.emit(self.index(rows[0], 0), self.index(rows[-1], len(COLUMNS) - 1))

    def rowCount(self, parent=QtCore.QModelIndex()) -> int:
        return 0 if parent.isValid() else len(self.gaps)

    def columnCount(self, parent=QtCore.QModelIndex()) -> int:
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section, orientation, role=QtCore.Qt.ItemDataRole.DisplayRole):
        if orientation == QtCore.Qt.Orientation.Horizontal and role == QtCore.Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        if orientation == QtCore.Qt.Orientation.Horizontal and role == QtCore.Qt.ItemDataRole.ToolTipRole:
            return HEADER_TIPS.get(COLUMNS[section])
        return None

    def value(self, row: int, name: str):
        """One cell's plain value (number, text or None)."""
        fixed = self.static.get(name)
        if fixed is not None:
            return fixed[row]
        e = self.shown.entries[self.gaps[row]]
        if name == "State":
            return e.state
        c = e.candidate
        if c is None:
            return None if name == "Quality" else ""
        quality = None if c.quality is None else c.quality * self.to_mm
        if name == "Settings":
            return ("⇄ " if e.previous is not None else "") + provenance.short_text(c, e.request)
        return {"Quality": quality, "Method": c.method, "Group": c.group}[name]

    def data(self, index, role=QtCore.Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or self.session is None or role not in ROLES:
            return None
        return self.cell(index.row(), index.column(), role)

    def _busy_or_noted(self, row: int) -> bool:
        return self.gaps[row] in self.refining or bool(self.shown.entries[self.gaps[row]].note)

    def cell(self, row: int, column: int, role):
        name = COLUMNS[column]
        quality = name == "Quality" and role in range_cell.ROLES
        if quality and not (role == QtCore.Qt.ItemDataRole.ToolTipRole and self._busy_or_noted(row)):
            return range_cell.error_cell(self.shown, [self.gaps[row]], self.to_mm, role)
        if role == SORT_ROLE:
            v = self.value(row, name)
            return float("inf") if v is None and name == "Quality" else v
        if role == GAP_ROLE:
            return self.gaps[row]
        if role == GROUP_ROLE:
            return [self.gaps[row]]
        if role == QtCore.Qt.ItemDataRole.FontRole and name == "State" and self.gaps[row] in self.refining:
            font = QtGui.QFont()
            font.setItalic(True)
            return font
        if role == QtCore.Qt.ItemDataRole.DisplayRole:
            v = self.value(row, name)
            if name == "Seconds":
                return f"{v:.2f}"
            if name == "State" and self.gaps[row] in self.refining:  # the tooltip says more
                return REFINING if v == State.CANDIDATE else "filling…" if v == State.UNFILLED else v
            if name == "State" and v == State.UNFILLED and self.shown.entries[self.gaps[row]].note:
                return "unfilled (!)"
            return v
        if role == QtCore.Qt.ItemDataRole.ToolTipRole:
            e = self.shown.entries[self.gaps[row]]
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
        if role == QtCore.Qt.ItemDataRole.ForegroundRole and name == "State":
            return QtGui.QBrush(QtGui.QColor(*STATE_COLOURS[self.shown.state(self.gaps[row])]))
        if role == QtCore.Qt.ItemDataRole.TextAlignmentRole and name in NUMERIC:
            return int(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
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

    def parent(self, index=QtCore.QModelIndex()):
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

    def headerData(self, section, orientation, role=QtCore.Qt.ItemDataRole.DisplayRole):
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
    def data(self, index, role=QtCore.Qt.ItemDataRole.DisplayRole):
        if role not in ROLES or self.flat.session is None:
            return None
        rows = self.flat_rows(index)
        if not rows:
            return None
        if len(rows) == 1 and (index.internalId() != 0 or len(self.top[index.row()]) == 1):
            return self.flat.cell(rows[0], index.column(), role)
        return self._group_data(rows, COLUMNS[index.column()], role)

    def _group_data(self, rows: tuple[int, ...], name: str, role):
        fm, s = self.flat, self.flat.shown
        gaps = [fm.gaps[r] for r in rows]
        if role == GAP_ROLE:
            return gaps[0]
        if role == GROUP_ROLE:
            return gaps
        if name == "Quality" and role in range_cell.ROLES:
            return range_cell.error_cell(s, gaps, fm.to_mm, role)
        if role in (QtCore.Qt.ItemDataRole.DisplayRole, SORT_ROLE):
            v = self._group_value(rows, gaps, name)
            if role == SORT_ROLE:
                return v
            if name == "Seconds":
                return f"{v:.2f}"
            if name == "State" and any(g in fm.refining for g in gaps):
                return REFINING if v in (State.CANDIDATE, "mixed") else "filling…"
            return v
        if role == QtCore.Qt.ItemDataRole.ToolTipRole:
            labels = ", ".join(s.label(g) for g in gaps)
            who = {s.subject(g) for g in gaps} - {""}
            whose = f" of {', '.join(sorted(who))}" if who and len(set(s.subjects)) > 1 else ""
            return (
                f"{len(gaps)} gaps{whose} that vanished together: {labels}. Quality: the group's error range as "
                "one unit. F fills, A accepts, R rejects the whole group; with Shift, only the selected marker."
            )
        if role == QtCore.Qt.ItemDataRole.ForegroundRole and name == "State":
            states = {s.state(g) for g in gaps}
            return QtGui.QBrush(QtGui.QColor(*STATE_COLOURS[states.pop()])) if len(states) == 1 else None
        if role == QtCore.Qt.ItemDataRole.FontRole and name == "Marker":
            font = QtGui.QFont()
            font.setBold(True)
            return font
        if role == QtCore.Qt.ItemDataRole.TextAlignmentRole and name in NUMERIC:
            return int(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
        return None

    def _group_value(self, rows, gaps: list[Gap], name: str):
        fm, s = self.flat, self.flat.shown
        if name == "Marker":  # where actors share the take, whose markers they are
            who = {s.subject(g) for g in gaps} if len(set(s.subjects)) > 1 else set()
            return f"{who.pop()} · {len(gaps)} markers" if len(who) == 1 else f"{len(gaps)} markers"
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
