"""A traffic light for fill quality in the gap table: green, amber or red beside the figure.

The table shows each fill's error range in millimetres whatever the take's unit, so the
thresholds are in mm too, and the light reads the range's upper end (what the error may reach,
as calibrated, for 9 fills in 10): within the green one a fill is usually fine to accept after a
glance, beyond the amber one it needs a careful look (or another method). Studios differ in what
they tolerate (a hand for a game against a foot for gait analysis), so both are set in View >
Quality light thresholds and kept in the settings. A delegate paints the dot, so the table's models stay as they are.
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.panels.dialog_buttons import ok_cancel_defaults
from mocapfill_gui.gui.settings import QUALITY_AMBER, QUALITY_GREEN, AppSettings
from mocapfill_gui.gui.style import QUALITY_COLOURS
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.gui.table.roles import UPPER_ROLE

GREEN_MM = QUALITY_GREEN.default
AMBER_MM = QUALITY_AMBER.default


@dataclass(frozen=True)
class Thresholds:
    green_mm: float = GREEN_MM  # up to this: green
    amber_mm: float = AMBER_MM  # up to this: amber; beyond: red

    @classmethod
    def load(cls, settings: AppSettings | None) -> Thresholds:
        """The saved thresholds, or the defaults where they are missing or make no sense."""
        if settings is None:
            return cls()
        green, amber = settings.get(QUALITY_GREEN), settings.get(QUALITY_AMBER)
        return cls(green, amber) if 0 < green < amber else cls()

    def save(self, settings: AppSettings) -> None:
        settings.set(QUALITY_GREEN, self.green_mm)
        settings.set(QUALITY_AMBER, self.amber_mm)


def light(quality_mm: float | None, limits: Thresholds = Thresholds()) -> str | None:
    """The colour name for an estimated RMS error in mm (None: no estimate)."""
    if quality_mm is None:
        return None
    return "green" if quality_mm <= limits.green_mm else "amber" if quality_mm <= limits.amber_mm else "red"


def _quality(index: QtCore.QModelIndex) -> float | None:
    """The upper end of the row's error range in mm (its estimate where it has no range)."""
    value = index.data(UPPER_ROLE)
    return float(value) if isinstance(value, (int, float)) else None


class QualityLight(QtWidgets.QStyledItemDelegate):
    """Paints the quality figure with a coloured dot at the left of its cell."""

    def __init__(self, parent: QtWidgets.QAbstractItemView, limits: Thresholds):
        super().__init__(parent)
        self.limits = limits

    def set_limits(self, limits: Thresholds) -> None:
        self.limits = limits
        view = self.parent()
        if isinstance(view, QtWidgets.QAbstractItemView):
            view.viewport().update()

    def initStyleOption(self, option: QtWidgets.QStyleOptionViewItem, index) -> None:
        """ "12, 7–20" where it fits, else the interval alone ("7–20"): never an elided centre."""
        super().initStyleOption(option, index)
        text = option.text
        room = option.rect.width() - 22  # the dot and the margins
        if ", " in text and option.fontMetrics.horizontalAdvance(text) > room:
            option.text = text.split(", ", 1)[1]

    def paint(self, painter: QtGui.QPainter, option: QtWidgets.QStyleOptionViewItem, index) -> None:
        super().paint(painter, option, index)
        colour = light(_quality(index), self.limits)
        if colour is None:
            return
        r = option.rect
        size = max(6, min(10, r.height() - 8))
        painter.save()
        painter.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing)
        painter.setPen(QtCore.Qt.PenStyle.NoPen)
        painter.setBrush(QtGui.QColor(*QUALITY_COLOURS[colour]))
        painter.drawEllipse(QtCore.QRectF(r.left() + 4, r.center().y() - size / 2 + 1, size, size))
        painter.restore()

    def helpEvent(self, event, view, option, index) -> bool:
        colour = light(_quality(index), self.limits)
        if colour is not None and event.type() == QtCore.QEvent.Type.ToolTip:
            basis = index.data(QtCore.Qt.ItemDataRole.ToolTipRole) or ""
            g, a = self.limits.green_mm, self.limits.amber_mm
            words = {
                "green": f"may reach {_quality(index):.1f} mm: within {g:g} mm",
                "amber": f"may reach {_quality(index):.1f} mm: {g:g}-{a:g} mm, look at it",
                "red": f"may reach {_quality(index):.1f} mm: over {a:g} mm, check it or try another method",
            }[colour]
            QtWidgets.QToolTip.showText(event.globalPos(), f"{colour} ({words}). {basis}".strip(), view)
            return True
        return super().helpEvent(event, view, option, index)


def install(view: QtWidgets.QAbstractItemView, settings: AppSettings | None = None) -> QualityLight:
    """Put the light on the Quality column of ``view`` (the gap table), with the saved thresholds."""
    delegate = QualityLight(view, Thresholds.load(settings))
    view.setItemDelegateForColumn(COLUMNS.index("Quality"), delegate)
    return delegate


class ThresholdDialog(QtWidgets.QDialog):
    """The two thresholds, in mm; amber always stays above green."""

    def __init__(self, parent, limits: Thresholds):
        super().__init__(parent)
        self.setWindowTitle("Quality light thresholds")
        self.green = self._box(limits.green_mm)
        self.amber = self._box(limits.amber_mm)
        self.green.valueChanged.connect(lambda v: self.amber.setMinimum(v + 0.1))
        self.amber.setMinimum(limits.green_mm + 0.1)
        form = QtWidgets.QFormLayout(self)
        form.addRow(QtWidgets.QLabel("Upper end of a fill's error range, in mm whatever the take's unit:"))
        form.addRow("green up to", self.green)
        form.addRow("amber up to (red beyond)", self.amber)
        form.addRow(ok_cancel_defaults(self, "Defaults", self._defaults))

    def _defaults(self) -> None:
        self.green.setValue(GREEN_MM)
        self.amber.setValue(AMBER_MM)

    @staticmethod
    def _box(value: float) -> QtWidgets.QDoubleSpinBox:
        box = QtWidgets.QDoubleSpinBox()
        box.setRange(0.1, 10000.0)
        box.setDecimals(1)
        box.setSuffix(" mm")
        box.setValue(value)
        return box

    def limits(self) -> Thresholds:
        return Thresholds(self.green.value(), max(self.amber.value(), self.green.value() + 0.1))


def edit_thresholds(parent: QtWidgets.QWidget, delegate: QualityLight, settings: AppSettings) -> bool:
    """Ask for new thresholds; on OK they colour the table at once and are kept for next time."""
    dlg = ThresholdDialog(parent, delegate.limits)
    if not dialogs.run_dialog(dlg):
        return False
    limits = dlg.limits()
    limits.save(settings)
    delegate.set_limits(limits)
    return True
