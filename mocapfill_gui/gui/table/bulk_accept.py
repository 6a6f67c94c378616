"""The "Accept all better than" controls: the limit kept for next time, and Shift+click.

The limit is what a studio tolerates, like the quality light's thresholds, so it is kept in the
settings rather than falling back to the default after a restart. Shift+click asks to judge each
marker of a group by its own range instead of the group as one unit (review/ranges.py).
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

THRESHOLD_KEY = "review/accept_better_mm"
THRESHOLD_MM = 5.0


def remember_threshold(box: QtWidgets.QDoubleSpinBox, settings: QtCore.QSettings | None) -> None:
    """``box`` set to the limit last chosen (the default where none or nonsense is kept), and
    every change kept."""
    if settings is None:
        return
    try:
        value = float(settings.value(THRESHOLD_KEY, THRESHOLD_MM))
    except (TypeError, ValueError):
        value = THRESHOLD_MM
    box.setValue(value if 0 < value <= box.maximum() else THRESHOLD_MM)
    box.valueChanged.connect(lambda v: settings.setValue(THRESHOLD_KEY, float(v)))


class ShiftWatch(QtCore.QObject):
    """Whether Shift was held when ``button`` was last clicked (by mouse or keyboard)."""

    def __init__(self, button: QtWidgets.QAbstractButton):
        super().__init__(button)
        self.held = False
        button.installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:
        if event.type() in (QtCore.QEvent.MouseButtonRelease, QtCore.QEvent.KeyRelease):
            self.held = bool(event.modifiers() & QtCore.Qt.ShiftModifier)
        return False
