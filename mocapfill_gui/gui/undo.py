"""Hosts the core's pure do/undo commands in a QUndoStack (Edit menu, Ctrl+Z / Ctrl+Shift+Z)."""

from __future__ import annotations

from collections.abc import Callable

from PySide6 import QtGui

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.review.session import Command, ReviewSession


class SessionCommand(QtGui.QUndoCommand):
    """``show(gaps)`` runs after an undo or a redo (not the first do), so the window can bring
    the gaps that just changed into view: the technician sees what Ctrl+Z took back."""

    def __init__(self, session: ReviewSession, cmd: Command, show: Callable[[list[Gap]], None] | None = None):
        super().__init__(cmd.text)
        self.session = session
        self.cmd = cmd
        self.show = show
        self._done = False

    def _gaps(self) -> list[Gap]:
        """Every gap command snapshots the gaps it touches; a finding's command its findings (not shown here)."""
        return [g for g in getattr(self.cmd, "before", {}) if isinstance(g, Gap)]

    def redo(self) -> None:  # QUndoStack.push calls this once to do the command
        self.session.execute(self.cmd)
        if self._done and self.show is not None:
            self.show(self._gaps())
        self._done = True

    def undo(self) -> None:
        self.session.revert(self.cmd)
        if self.show is not None:
            self.show(self._gaps())


def push(stack: QtGui.QUndoStack, session: ReviewSession, cmd: Command, show=None) -> None:
    stack.push(SessionCommand(session, cmd, show))
