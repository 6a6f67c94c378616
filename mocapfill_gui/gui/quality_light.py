"""A traffic light for fill quality in the gap table: green, amber or red beside the figure.

The table shows quality in millimetres whatever the take's unit, so the thresholds are in mm
too: within GREEN_MM a fill is usually fine to accept after a glance, beyond AMBER_MM it needs
a careful look (or another method). A delegate paints the dot, so the table's models stay as
they are.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui.gap_table import COLUMNS

GREEN_MM = 10.0
AMBER_MM = 30.0
COLOURS = {"green": (60, 180, 75), "amber": (240, 170, 40), "red": (220, 60, 50)}


def light(quality_mm: float | None) -> str | None:
    """The colour name for an estimated RMS error in mm (None: no estimate)."""
    if quality_mm is None:
        return None
    return "green" if quality_mm <= GREEN_MM else "amber" if quality_mm <= AMBER_MM else "red"


def _quality(index: QtCore.QModelIndex) -> float | None:
    text = index.data(QtCore.Qt.DisplayRole)
    try:
        return float(text) if text not in (None, "") else None
    except (TypeError, ValueError):
        return None


class QualityLight(QtWidgets.QStyledItemDelegate):
    """Paints the quality figure with a coloured dot at the left of its cell."""

    def paint(self, painter: QtGui.QPainter, option: QtWidgets.QStyleOptionViewItem, index) -> None:
        super().paint(painter, option, index)
        colour = light(_quality(index))
        if colour is None:
            return
        r = option.rect
        size = max(6, min(10, r.height() - 8))
        painter.save()
        painter.setRenderHint(QtGui.QPainter.Antialiasing)
        painter.setPen(QtCore.Qt.NoPen)
        painter.setBrush(QtGui.QColor(*COLOURS[colour]))
        painter.drawEllipse(QtCore.QRectF(r.left() + 4, r.center().y() - size / 2 + 1, size, size))
        painter.restore()

    def helpEvent(self, event, view, option, index) -> bool:
        colour = light(_quality(index))
        if colour is not None and event.type() == QtCore.QEvent.ToolTip:
            basis = index.data(QtCore.Qt.ToolTipRole) or ""
            words = {
                "green": f"within {GREEN_MM:g} mm",
                "amber": f"{GREEN_MM:g}-{AMBER_MM:g} mm: look at it",
                "red": f"over {AMBER_MM:g} mm: check it, or try another method",
            }[colour]
            QtWidgets.QToolTip.showText(event.globalPos(), f"{colour} ({words}). {basis}".strip(), view)
            return True
        return super().helpEvent(event, view, option, index)


def install(view: QtWidgets.QAbstractItemView) -> QualityLight:
    """Put the light on the Quality column of ``view`` (the gap table)."""
    delegate = QualityLight(view)
    view.setItemDelegateForColumn(COLUMNS.index("Quality"), delegate)
    return delegate
