"""The menu actions the window's parts read (the checkable toggles, undo and redo, the recent
files menu), built by ``menus.build_menus``."""

from __future__ import annotations

from dataclasses import dataclass

from PySide6 import QtGui, QtWidgets


@dataclass
class Actions:
    recent_menu: QtWidgets.QMenu
    export: QtGui.QAction
    export_trc: QtGui.QAction
    export_csv: QtGui.QAction
    undo: QtGui.QAction
    redo: QtGui.QAction
    play: QtGui.QAction
    loop: QtGui.QAction
    follow: QtGui.QAction
    tests: QtGui.QAction
    neighbours: dict[str, QtGui.QAction]
    speed_box: QtWidgets.QComboBox
