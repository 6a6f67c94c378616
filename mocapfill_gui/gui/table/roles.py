"""The gap table's own item roles, apart from the models so the error cell can share them."""

from __future__ import annotations

from PySide6 import QtCore

SORT_ROLE = QtCore.Qt.ItemDataRole.UserRole + 1  # what the proxy sorts by (numbers as numbers)
GAP_ROLE = QtCore.Qt.ItemDataRole.UserRole + 2
GROUP_ROLE = QtCore.Qt.ItemDataRole.UserRole + 3  # every gap a row stands for (a group row: all its members)
UPPER_ROLE = QtCore.Qt.ItemDataRole.UserRole + 4  # the upper end of the error range in mm: what the light reads
