"""Two notes laid over the window's views: "opening …" while a take or a prior loads, and the
first-use hint (select a gap, F, A or R) until the technician has made a first decision.

Both are children of the window laid over its central area (a child of the central splitter
would become one of its panes), so the window paints at once and the views keep their size;
the busy note ticks four times a second (elapsed seconds), never a busy animation (each
repaint composites the whole window, GL view included).
"""

from __future__ import annotations

import time

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.gui.settings import HINT_DONE, AppSettings
from mocapfill_gui.gui.style import BUSY_NOTE, HINT_NOTE


class _Over(QtWidgets.QFrame):
    """A frame over ``area`` (a widget of ``window``), following it as it moves and resizes."""

    def __init__(self, window: QtWidgets.QWidget, area: QtWidgets.QWidget):
        super().__init__(window)
        self.host = window
        self.area = area
        area.installEventFilter(self)

    def _style(self, name: str, background: str, border: str, text: str) -> None:
        self.setObjectName(name)
        self.setStyleSheet(
            f"#{name} {{ background: {background}; border: 1px solid {border}; border-radius: 6px; }}"
            f"QLabel {{ color: {text}; background: transparent; }}"
        )

    def area_rect(self) -> QtCore.QRect:
        top_left = self.area.mapTo(self.host, QtCore.QPoint(0, 0))
        return QtCore.QRect(top_left, self.area.size())

    def eventFilter(self, obj, ev) -> bool:
        if obj is self.area and ev.type() in (QtCore.QEvent.Type.Resize, QtCore.QEvent.Type.Move) and self.isVisible():
            self._place()
        return False

    def _place(self) -> None:
        raise NotImplementedError


class BusyOverlay(_Over):
    def __init__(self, window: QtWidgets.QWidget, area: QtWidgets.QWidget):
        super().__init__(window, area)
        self._style("busy_overlay", *BUSY_NOTE)
        self.title = QtWidgets.QLabel("")
        font = self.title.font()
        font.setPointSizeF(font.pointSizeF() * 1.25)
        font.setBold(True)
        self.title.setFont(font)
        self.detail = QtWidgets.QLabel("")
        self.detail.setWordWrap(True)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(18, 14, 18, 14)
        lay.addWidget(self.title)
        lay.addWidget(self.detail)
        self.tasks: dict[str, tuple[str, float]] = {}  # key -> (what, since)
        self.timer = QtCore.QTimer(self)
        self.timer.setInterval(250)
        self.timer.timeout.connect(self._tick)
        self.hide()

    @property
    def active(self) -> bool:
        return bool(self.tasks)

    def start(self, key: str, text: str) -> None:
        self.tasks[key] = (text, time.monotonic())
        self._tick()
        self.show()
        self.raise_()
        self.timer.start()

    def stop(self, key: str) -> None:
        self.tasks.pop(key, None)
        if not self.tasks:
            self.timer.stop()
            self.hide()
        else:
            self._tick()

    def _tick(self) -> None:
        if not self.tasks:
            return
        now = time.monotonic()
        items = list(self.tasks.values())
        self.title.setText(items[0][0])
        lines = [f"{what} … {now - since:.1f} s" for what, since in items[1:]]
        lines.append(f"{now - items[0][1]:.1f} s; the window stays usable meanwhile")
        self.detail.setText("\n".join(lines))
        self._place()

    def _place(self) -> None:
        r = self.area_rect()
        w = min(460, max(r.width() - 40, 200))
        self.setFixedWidth(w)
        self.adjustSize()
        self.move(r.x() + (r.width() - w) // 2, r.y() + max((r.height() - self.height()) // 3, 10))


class FirstUseHint(_Over):
    """The three steps of a review, shown low in the central area until the first decision (or "Got it")."""

    dismissed = QtCore.Signal()

    TEXT = (
        "<b>Reviewing a take in three steps</b><br>"
        "1&nbsp;&nbsp;<b>Select a gap</b>: click it in the timeline or the gap table (the worst is selected)<br>"
        "2&nbsp;&nbsp;<b>F</b> fills it with the method in the Fill panel<br>"
        "3&nbsp;&nbsp;<b>A</b> accepts the fill, <b>R</b> rejects it (Ctrl+Z undoes); Ctrl+E exports the accepted fills"
    )

    def __init__(self, window: QtWidgets.QWidget, area: QtWidgets.QWidget):
        super().__init__(window, area)
        self._style("first_use_hint", *HINT_NOTE)
        self.label = QtWidgets.QLabel(self.TEXT)
        self.label.setTextFormat(QtCore.Qt.TextFormat.RichText)
        self.close_btn = QtWidgets.QPushButton("Got it")
        self.close_btn.setToolTip("this hint does not come back (Help > Keyboard shortcuts lists every key)")
        self.close_btn.clicked.connect(self.dismiss)
        lay = QtWidgets.QHBoxLayout(self)
        lay.setContentsMargins(12, 8, 10, 8)
        lay.addWidget(self.label, 1)
        lay.addWidget(self.close_btn, 0, QtCore.Qt.AlignmentFlag.AlignTop)
        self.settings: AppSettings | None = None  # where "Got it" is kept, once offered
        self.hide()

    def offer(self, settings: AppSettings, again: bool = False) -> None:
        """Show the hint unless the technician has done without it before (``again``: Help menu)."""
        if not again and settings.get(HINT_DONE):
            return
        self.settings = settings
        self.show()
        self._place()
        self.raise_()

    def dismiss(self) -> None:
        if self.settings is not None:
            self.settings.set(HINT_DONE, True)
        if self.isVisible():
            self.hide()
            self.dismissed.emit()

    def _place(self) -> None:
        """Bottom right of the area (over the lower curves), never wider than the area."""
        r = self.area_rect()
        self.label.setWordWrap(False)
        hint = self.sizeHint()
        if hint.width() > r.width() - 24:  # a narrow window: the lines wrap
            self.label.setWordWrap(True)
        w = min(hint.width(), max(r.width() - 24, 200))
        lay = self.layout()
        h = lay.heightForWidth(w) if lay is not None and lay.hasHeightForWidth() else hint.height()
        self.resize(w, max(h, hint.height() if not self.label.wordWrap() else h))
        self.move(r.x() + max(r.width() - self.width() - 16, 8), r.y() + max(r.height() - self.height() - 40, 8))
