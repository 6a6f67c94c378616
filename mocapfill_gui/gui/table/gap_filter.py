"""The gap table's filter and sort proxy: rows by state and by actor; a group row stays while
any of its gaps passes."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

from PySide6 import QtCore

from mocapfill_gui.gui.table.models import SORT_ROLE
from mocapfill_gui.review.session import STATES

if TYPE_CHECKING:
    from mocapfill_gui.gui.table.models import GroupedModel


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
        tree = cast("GroupedModel", self.sourceModel())  # the gap table's (grouped) model, always
        flat = tree.flat
        if flat.session is None:
            return False
        if self.states == set(STATES) and self.subject is None:
            return True
        rows = tree.flat_rows(tree.index(row, 0, parent))
        s = flat.session
        return any(
            s.state(flat.gaps[r]) in self.states and (self.subject is None or s.subject(flat.gaps[r]) == self.subject)
            for r in rows
        )
