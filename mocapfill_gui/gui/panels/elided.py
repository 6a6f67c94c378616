"""A one-line label that elides its text to the room it has, the whole text in its tooltip.

A QLabel asks for the width of its whole text, so a long status line or note widens its dock
or pushes its neighbours off; this one takes what the layout gives it and never changes
height, so a line that appears or grows moves nothing below it.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets


class ElidedLabel(QtWidgets.QLabel):
    """``text()`` is the whole text; it is painted elided at the right, one line high."""

    def __init__(self, text: str = "", parent=None, min_chars: int = 4):
        super().__init__(text, parent)
        self.min_chars = min_chars
        # as wide as its text where there is room, down to a few characters where there is not
        self.setSizePolicy(QtWidgets.QSizePolicy.Policy.Preferred, QtWidgets.QSizePolicy.Policy.Fixed)
        self.setFixedHeight(self.fontMetrics().height() + 2)
        self.setTextFormat(QtCore.Qt.TextFormat.PlainText)

    def setText(self, text: str) -> None:
        super().setText(text)
        self.setToolTip(text if self.elided() else "")

    def elided(self) -> bool:
        return self.fontMetrics().horizontalAdvance(self.text()) > self.contentsRect().width()

    def shown_text(self) -> str:
        room = self.contentsRect().width()
        return self.fontMetrics().elidedText(self.text(), QtCore.Qt.TextElideMode.ElideRight, room)

    def sizeHint(self) -> QtCore.QSize:
        return QtCore.QSize(self.fontMetrics().horizontalAdvance(self.text()) + 4, self.height())

    def minimumSizeHint(self) -> QtCore.QSize:
        return QtCore.QSize(self.fontMetrics().horizontalAdvance("x" * self.min_chars), self.height())

    def resizeEvent(self, ev: QtGui.QResizeEvent) -> None:
        super().resizeEvent(ev)
        self.setToolTip(self.text() if self.elided() else "")

    def paintEvent(self, _ev: QtGui.QPaintEvent) -> None:
        p = QtGui.QPainter(self)
        p.setPen(self.palette().color(self.foregroundRole()))
        flags = int(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignVCenter)
        p.drawText(self.contentsRect(), flags, self.shown_text())
        p.end()
