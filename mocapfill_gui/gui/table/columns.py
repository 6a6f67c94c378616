"""The gap table's columns as a technician reads them: lengths beside the frames, settings beside
the method, widths that fit their header and content, and a header menu to show or hide any.

In a narrow column (a 1024-pixel screen) the widths shrink to their content, the numbers'
headers elide ("Sec…", their tooltips say them whole), so State, Quality and Method stay in
view without scrolling; any cell whose text is cut shows it whole in its tooltip.

Only the view is arranged (visual order, widths, hidden columns); the model's column list
stays as it is, so other code that addresses columns by name is unaffected.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui.settings import TABLE_HIDDEN, AppSettings
from mocapfill_gui.gui.table.models import COLUMNS

# (column, the column it follows): the error range a fill is judged by right after its marker
AFTER = (("Quality", "Marker"), ("Seconds", "Frames"), ("Settings", "Method"))
HIDDEN_BY_DEFAULT = ("Group",)
SAMPLE = {  # the widest content each column usually holds
    "First": "00000",
    "Last": "00000",
    "Frames": "0000",
    "Seconds": "00.00",
    "State": "candidate",
    "Quality": "000, 000–000",  # the range: centre, low–high (the light beside it: LIGHT)
    "Method": "auto:rigid",
    "Settings": "⇄ k 32 · 1/30/1000",
}
PAD = 12  # a cell's margins
SORT_ARROW = 10  # the sorted column's header also draws its arrow
LIGHT = 14  # the quality light's dot, left of the figure
COMPACT_PAD = 6
MIN_MARKER = 60  # a narrow table's Marker column gives up its width down to this (labels elided in the middle)
ELIDE_HEADERS = ("Frames", "Seconds")  # a narrow table cuts these headers first (their content is short)
COMPACT_QUALITY = "00–000"  # a tightened error cell holds the interval alone (quality_light drops the centre)


class ElidedTips(QtWidgets.QStyledItemDelegate):
    """A cell whose text is cut shows it whole in its tooltip (with the model's tooltip, if any).
    Marker labels are cut in the middle, so "boite:gauche_ext" and "boite:gauche_int" differ."""

    def initStyleOption(self, option, index) -> None:
        super().initStyleOption(option, index)
        if index.column() == COLUMNS.index("Marker") and not index.model().hasChildren(index):
            option.textElideMode = QtCore.Qt.TextElideMode.ElideMiddle  # a label (a group row: at the right)

    def helpEvent(self, event, view, option, index) -> bool:
        if event is not None and event.type() == QtCore.QEvent.Type.ToolTip and view is not None:
            text = index.data(QtCore.Qt.ItemDataRole.DisplayRole)
            text = "" if text is None else str(text)
            room = option.rect.width() - 8
            if text and option.fontMetrics.horizontalAdvance(text) > room:
                tip = index.data(QtCore.Qt.ItemDataRole.ToolTipRole)
                QtWidgets.QToolTip.showText(event.globalPos(), f"{text}\n{tip}" if tip else text, view)
                return True
        return super().helpEvent(event, view, option, index)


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
    view.setItemDelegate(ElidedTips(view))
    view.setTextElideMode(QtCore.Qt.TextElideMode.ElideRight)
    header.setTextElideMode(QtCore.Qt.TextElideMode.ElideRight)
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


def widths(
    view, labels: list[str], compact: int = 0, last_frame: int = 99999, room: int | None = None
) -> dict[str, int]:
    """Each column's width from the font: its header and the widest usual content. ``compact``
    1: tighter margins; 2: also the headers of ``ELIDE_HEADERS`` elided to their content and the
    error cell sized for its interval alone (``COMPACT_QUALITY``); 3:
    also the Marker column narrowed to what ``room`` leaves it (labels elided in the middle,
    never below ``MIN_MARKER``). ``last_frame``: the largest frame number First and Last show."""
    fm = view.fontMetrics()
    sorted_col = view.header().sortIndicatorSection() if view.isSortingEnabled() else -1
    digits = "0" * max(len(str(last_frame)), 3)
    bold = QtGui.QFont(view.font())
    bold.setBold(True)
    group = QtGui.QFontMetrics(bold).horizontalAdvance("00 markers") + view.indentation() + 14  # a group's row
    pad = COMPACT_PAD if compact else PAD
    out: dict[str, int] = {}
    for i, name in enumerate(COLUMNS):
        content = digits if name in ("First", "Last") else SAMPLE.get(name, "")
        if name == "Quality" and compact >= 2:
            content = COMPACT_QUALITY
        if name == "Marker":
            content = max(labels, key=fm.horizontalAdvance) if labels else "MARKER"
        head = 0 if compact >= 2 and name in ELIDE_HEADERS else fm.horizontalAdvance(name)
        head += SORT_ARROW if i == sorted_col else 0
        extra = LIGHT if name == "Quality" else 0
        width = max(head, fm.horizontalAdvance(content) + extra) + pad
        if name == "Marker":  # a group's member rows are indented under it (with the expand arrow)
            indent = view.indentation() + 14 if hasattr(view, "indentation") else 0
            width = max(min(width + indent, 160), group)
        out[name] = width
    if compact >= 3 and room is not None:
        rest = up_to_method(view, out) - out["Marker"]
        out["Marker"] = max(min(out["Marker"], room - rest), MIN_MARKER)
    return out


def needed(view, w: dict[str, int]) -> int:
    """The width the visible columns need, scroll bar and frame included."""
    total = sum(w[name] for i, name in enumerate(COLUMNS) if not view.isColumnHidden(i))
    return total + view.style().pixelMetric(QtWidgets.QStyle.PixelMetric.PM_ScrollBarExtent) + 4


def up_to_method(view, w: dict[str, int]) -> int:
    """The width of the visible columns from the left up to Method (what must show unscrolled)."""
    header = view.header()
    stop = header.visualIndex(COLUMNS.index("Method"))
    cols = [i for i in range(len(COLUMNS)) if header.visualIndex(i) <= stop and not view.isColumnHidden(i)]
    bar = view.style().pixelMetric(QtWidgets.QStyle.PixelMetric.PM_ScrollBarExtent)
    return sum(w[COLUMNS[i]] for i in cols) + bar + 4


COMPACT_STEPS = 3


def fit(view, labels: list[str], room: int | None = None, last_frame: int = 99999) -> int:
    """Set the widths: the fullest whose columns up to Method fit in ``room`` (None: full),
    tightened step by step where they do not; returns the width the full columns need, so a
    first start can make the dock wide enough for them."""
    full = widths(view, labels, last_frame=last_frame)
    step, chosen = 0, full
    while room is not None and step < COMPACT_STEPS and up_to_method(view, chosen) > room:
        step += 1
        chosen = widths(view, labels, compact=step, last_frame=last_frame, room=room)
    for i, name in enumerate(COLUMNS):
        view.setColumnWidth(i, chosen[name])
    view.compact_columns = step  # for the layout (and tests): how far the widths were tightened
    return needed(view, full)


def compact_step(view, labels: list[str], room: int, last_frame: int = 99999) -> int:
    """How far the widths must be tightened for the columns up to Method to fit ``room``."""
    step = 0
    while step < COMPACT_STEPS and up_to_method(view, widths(view, labels, step, last_frame, room)) > room:
        step += 1
    return step
