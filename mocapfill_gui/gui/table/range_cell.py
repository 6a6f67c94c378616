"""The gap table's error cell: a fill's range ("12, 7–20" mm), sorted and lit by its upper end.

One function answers every role of that cell, for a gap's row and for a group's, so the flat
and the grouped model show the same; a candidate from a review saved before ranges shows its
estimate as before.
"""

from __future__ import annotations

from collections.abc import Sequence

from PySide6 import QtCore

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.gui.table.roles import SORT_ROLE, UPPER_ROLE
from mocapfill_gui.review import ranges
from mocapfill_gui.review.session import ReviewSession

HEADER = "error of the fill in mm: the centre, then the 80 % range (sorted by its upper end); hover for its basis"


def error_cell(session: ReviewSession, gaps: Sequence[Gap], to_mm: float, role):
    """DisplayRole, SORT_ROLE, UPPER_ROLE and ToolTipRole of the error cell of ``gaps`` (a row)."""
    r = ranges.unit_range(session, gaps)
    top = ranges.upper(session, gaps)
    if role in (SORT_ROLE, UPPER_ROLE):
        return (float("inf") if role == SORT_ROLE else None) if top is None else top * to_mm
    if role == QtCore.Qt.ItemDataRole.DisplayRole:
        if r is not None:
            return r.short(to_mm)
        return "" if top is None else f"{top * to_mm:.1f}"
    if role == QtCore.Qt.ItemDataRole.ToolTipRole:
        own = _own_basis(session, gaps)
        if r is None:
            return own or None
        return r.said(to_mm) + (f". The method's own estimate: {own}" if own else "")
    return None


def _own_basis(session: ReviewSession, gaps: Sequence[Gap]) -> str:
    if len(gaps) != 1:
        return ""
    c = session.entries[gaps[0]].candidate
    return c.quality_basis if c is not None else ""


ROLES = frozenset({QtCore.Qt.ItemDataRole.DisplayRole, SORT_ROLE, UPPER_ROLE, QtCore.Qt.ItemDataRole.ToolTipRole})
