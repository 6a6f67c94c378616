"""The mouse wheel over a slider, spin box or list box in a scrolling panel scrolls the panel.

Qt gives a wheel turned over such a control to the control: scrolling down the Fill dock
moved the Motion weight from 30 to 20.9 on the way, silently changing the next fill. Here the
wheel changes a control only while it has the keyboard focus (clicked or tabbed into); over
any other it scrolls the panel, as a browser does with the fields of a long form.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

GUARDED = (QtWidgets.QAbstractSlider, QtWidgets.QAbstractSpinBox, QtWidgets.QComboBox)


class WheelGuard(QtCore.QObject):
    def __init__(self, area: QtWidgets.QScrollArea):
        super().__init__(area)
        self.area = area
        self.guarded: list[QtWidgets.QWidget] = []

    def watch(self, root: QtWidgets.QWidget) -> None:
        """Guard every slider, spin box and combo box under ``root`` (call once they exist)."""
        for w in root.findChildren(QtWidgets.QWidget):
            if isinstance(w, GUARDED) and w not in self.guarded:
                if w.focusPolicy() == QtCore.Qt.FocusPolicy.WheelFocus:
                    w.setFocusPolicy(QtCore.Qt.FocusPolicy.StrongFocus)  # a wheel alone gives no focus
                w.installEventFilter(self)
                self.guarded.append(w)

    def eventFilter(self, obj: QtCore.QObject, ev: QtCore.QEvent) -> bool:
        if ev.type() != QtCore.QEvent.Type.Wheel or not isinstance(obj, QtWidgets.QWidget):
            return False
        if obj.hasFocus() or (isinstance(obj, QtWidgets.QAbstractSpinBox) and obj.lineEdit().hasFocus()):
            return False  # the technician is at this control: the wheel changes it
        bar = self.area.verticalScrollBar()
        QtCore.QCoreApplication.sendEvent(bar, ev)  # the panel scrolls instead
        ev.accept()
        return True
