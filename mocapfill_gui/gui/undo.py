"""Hosts the core's pure do/undo commands in a QUndoStack (Edit menu, Ctrl+Z / Ctrl+Shift+Z)."""
from __future__ import annotations

from PySide6 import QtGui

from mocapfill_gui.core.review import Command, ReviewSession


class SessionCommand(QtGui.QUndoCommand):
    def __init__(self, session: ReviewSession, cmd: Command):
        super().__init__(cmd.text)
        self.session = session
        self.cmd = cmd

    def redo(self) -> None:  # QUndoStack.push calls this once to do the command
        self.session.execute(self.cmd)

    def undo(self) -> None:
        self.session.revert(self.cmd)


def push(stack: QtGui.QUndoStack, session: ReviewSession, cmd: Command) -> None:
    stack.push(SessionCommand(session, cmd))
