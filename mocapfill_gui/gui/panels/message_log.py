"""Every status-bar message, whole: in the bar's tooltip while it shows, and in View > Message log.

A status bar cuts a long line at its permanent fields ("auto: filled 14 of"), and a message
lasting eight seconds is gone when the technician looks up from the 3-D view. Each message
the bar shows is kept here with its time (the newest ``KEEP``), so none is lost.
"""

from __future__ import annotations

import time

from PySide6 import QtCore, QtGui, QtWidgets

KEEP = 500


class MessageLog(QtCore.QObject):
    """Listens to a status bar; ``entries`` are (clock time, text), oldest first."""

    added = QtCore.Signal(str)

    def __init__(self, bar: QtWidgets.QStatusBar):
        super().__init__(bar)
        self.bar = bar
        self.entries: list[tuple[str, str]] = []
        bar.messageChanged.connect(self._changed)

    def _changed(self, text: str) -> None:
        self.bar.setToolTip(text)  # the whole line, however little of it fits
        if not text or (self.entries and self.entries[-1][1] == text):
            return
        self.entries.append((time.strftime("%H:%M:%S"), text))
        del self.entries[:-KEEP]
        self.added.emit(text)

    def texts(self) -> list[str]:
        return [t for _, t in self.entries]

    def show(self, parent: QtWidgets.QWidget) -> MessageDialog:
        """The log in a window of its own (not modal: it follows new messages)."""
        dlg = MessageDialog(self, parent)
        dlg.show()
        return dlg


class MessageDialog(QtWidgets.QDialog):
    def __init__(self, log: MessageLog, parent: QtWidgets.QWidget):
        super().__init__(parent)
        self.setWindowTitle("Messages")
        self.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
        self.resize(640, 320)
        self.text = QtWidgets.QPlainTextEdit()
        self.text.setReadOnly(True)
        self.text.setLineWrapMode(QtWidgets.QPlainTextEdit.LineWrapMode.WidgetWidth)
        self.text.setPlainText("\n".join(f"{when}  {what}" for when, what in log.entries) or "no messages yet")
        self.text.moveCursor(QtGui.QTextCursor.MoveOperation.End)
        log.added.connect(self._added)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addWidget(self.text)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.close)
        lay.addWidget(buttons)
        self.log = log

    def _added(self, text: str) -> None:
        self.text.appendPlainText(f"{self.log.entries[-1][0]}  {text}")
