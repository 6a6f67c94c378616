"""The base of the main window's parts: each acts on the shared ``WindowState`` and the window's
widgets, and reaches another part through the window (every one of them a typed attribute)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mocapfill_gui.gui.window.main_window import MainWindow


class Part:
    def __init__(self, win: MainWindow) -> None:
        self.win = win
        self.state = win.state

    def say(self, text: str, ms: int = 0) -> None:
        """One line in the status bar (``ms``: how long; 0 until the next one)."""
        self.win.statusBar().showMessage(text, ms)
