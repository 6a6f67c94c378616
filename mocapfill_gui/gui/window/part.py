"""The base of the main window's parts: each acts on the shared ``WindowState`` and the window's
widgets (``Shell``), and is handed the few other parts it calls when it is made."""

from __future__ import annotations

from pathlib import Path

from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.settings import Setting
from mocapfill_gui.gui.window.shell import Shell


class Part:
    def __init__(self, win: Shell) -> None:
        self.win = win
        self.state = win.state

    def say(self, text: str, ms: int = 0) -> None:
        """One line in the status bar (``ms``: how long; 0 until the next one)."""
        self.win.statusBar().showMessage(text, ms)

    def refuse_if_read_only(self) -> bool:
        """Decisions and fills made here could not be saved: say so instead of making them."""
        store, take = self.state.store, self.state.take
        if store is None or take is None or not self.state.read_only:
            return False
        dialogs.message(
            self.win,
            "warning",
            "Review is read-only",
            f"{take.path}\n\nis being reviewed by {store.holder.describe()}.\n\n"
            "This window shows the decisions saved there but cannot change them. "
            "Open the take again once that review is closed.",
        )
        return True

    def start_folder(self, setting: Setting[str]) -> str:
        """Where a file dialog starts: the open take's folder, else where the last one of its
        kind ended, else the home folder."""
        take = self.state.take
        if take is not None and not self.state.demo and take.path.parent.is_dir():
            return str(take.path.parent)
        folder = self.win.settings.get(setting)
        return folder if folder and Path(folder).is_dir() else str(Path.home())
