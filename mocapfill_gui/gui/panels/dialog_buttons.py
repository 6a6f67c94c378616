"""The buttons of a small settings dialog: OK, Cancel and a reset to the defaults."""

from __future__ import annotations

from collections.abc import Callable

from PySide6 import QtWidgets


def ok_cancel_defaults(dialog: QtWidgets.QDialog, label: str, reset: Callable[[], None]) -> QtWidgets.QDialogButtonBox:
    """OK accepts ``dialog``, Cancel rejects it, ``label`` (a reset-role button) calls ``reset``."""
    box = QtWidgets.QDialogButtonBox.StandardButton
    buttons = QtWidgets.QDialogButtonBox(box.Ok | box.Cancel)
    defaults = QtWidgets.QPushButton(label)
    defaults.clicked.connect(reset)
    buttons.addButton(defaults, QtWidgets.QDialogButtonBox.ButtonRole.ResetRole)
    buttons.accepted.connect(dialog.accept)
    buttons.rejected.connect(dialog.reject)
    return buttons
