"""The "Accept all better than" controls: the limit kept for next time, and Shift+click.

The limit is what a studio tolerates, like the quality light's thresholds, so it is kept in the
settings rather than falling back to the default after a restart. Shift+click asks to judge each
marker of a group by its own range instead of the group as one unit (review/ranges.py).
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui.settings import ACCEPT_BETTER, AppSettings


def remember_threshold(box: QtWidgets.QDoubleSpinBox, settings: AppSettings | None) -> None:
    """``box`` set to the limit last chosen (the default where none or nonsense is kept), and
    every change kept."""
    if settings is None:
        return
    value = settings.get(ACCEPT_BETTER)
    box.setValue(value if 0 < value <= box.maximum() else ACCEPT_BETTER.default)
    box.valueChanged.connect(lambda v: settings.set(ACCEPT_BETTER, float(v)))


class ShiftWatch(QtCore.QObject):
    """Whether Shift was held when ``button`` was last clicked (by mouse or keyboard)."""

    def __init__(self, button: QtWidgets.QAbstractButton):
        super().__init__(button)
        self.held = False
        button.installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:
        if event.type() in (QtCore.QEvent.Type.MouseButtonRelease, QtCore.QEvent.Type.KeyRelease):
            self.held = bool(event.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier)
        return False
