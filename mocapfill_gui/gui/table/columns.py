"""The gap table's columns as a technician reads them: lengths beside the frames, settings beside
the method, widths that fit their header and content, and a header menu to show or hide any.

Only the view is arranged (visual order, widths, hidden columns); the model's column list
stays as it is, so other code that addresses columns by name is unaffected.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui.settings import TABLE_HIDDEN, AppSettings
from mocapfill_gui.gui.table.models import COLUMNS

AFTER = (("Seconds", "Frames"), ("Settings", "Method"))  # (column, the column it follows)
HIDDEN_BY_DEFAULT = ("Group",)
SAMPLE = {  # the widest content each column usually holds
    "First": "00000",
    "Last": "00000",
    "Frames": "0000",
    "Seconds": "00.00",
    "State": "candidate",
    "Quality": "000.0",
    "Method": "auto:rigid",
    "Settings": "⇄ k 32 · 1/30/1000",
}


def arrange(view: QtWidgets.QTreeView, settings: AppSettings | None = None) -> None:
    """Visual order and the header's show/hide menu (once, when the table is built)."""
    header = view.header()
    for name, after in AFTER:
        if name in COLUMNS and after in COLUMNS:
            src = header.visualIndex(COLUMNS.index(name))
            dst = header.visualIndex(COLUMNS.index(after)) + 1
            header.moveSection(src, dst if dst < src else dst - 1)
    saved = settings.get(TABLE_HIDDEN) if settings is not None else None
    hidden = tuple(saved) if saved is not None else HIDDEN_BY_DEFAULT
    for name in COLUMNS:
        if name in hidden and name != "Marker":
            view.setColumnHidden(COLUMNS.index(name), True)
    header.setContextMenuPolicy(QtCore.Qt.ContextMenuPolicy.CustomContextMenu)
    header.customContextMenuRequested.connect(lambda pos: _menu(view, header, pos, settings))


def _menu(view, header, pos, settings) -> None:
    menu = QtWidgets.QMenu(view)
    for i, name in enumerate(COLUMNS):
        if name in ("Marker", "Subject"):  # Subject follows the take (shown only where actors share it)
            continue
        a = menu.addAction(name)
        a.setCheckable(True)
        a.setChecked(not view.isColumnHidden(i))
        a.toggled.connect(lambda on, i=i: _toggle(view, i, on, settings))
    menu.popup(header.mapToGlobal(pos))
    view._column_menu = menu  # for tests: the menu shown last


def _toggle(view, column: int, shown: bool, settings) -> None:
    view.setColumnHidden(column, not shown)
    if settings is not None:
        settings.set(TABLE_HIDDEN, [n for i, n in enumerate(COLUMNS) if view.isColumnHidden(i) and n != "Subject"])


def fit(view, labels: list[str]) -> int:
    """Widths from the font (header text and the widest usual content); returns the width the
    visible columns need, so the dock can be made wide enough for them."""
    fm = view.fontMetrics()
    pad = 16  # margins and the sort arrow
    total = 0
    for i, name in enumerate(COLUMNS):
        content = SAMPLE.get(name, "")
        if name == "Marker":
            content = max(labels, key=fm.horizontalAdvance) if labels else "MARKER"
        width = max(fm.horizontalAdvance(name), fm.horizontalAdvance(content)) + pad
        if name == "Marker":  # a group's member rows are indented under it (with the expand arrow)
            indent = view.indentation() + 14 if hasattr(view, "indentation") else 0
            width = max(min(width + indent, 160), view.columnWidth(i))  # the table's own fit (group rows)
        view.setColumnWidth(i, width)
        if not view.isColumnHidden(i):
            total += width
    return total + view.style().pixelMetric(QtWidgets.QStyle.PixelMetric.PM_ScrollBarExtent) + 4
