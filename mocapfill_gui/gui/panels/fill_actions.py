"""The fill's buttons, its progress and Cancel: one compact block that never scrolls away.

It sits at the top of the Fill dock, above the candidate box and the panel's settings (which
scroll in a short window), so Fill, the bar and Cancel are in view at 1024 x 700 too. The bar
names the stage and the fraction done; the line under it, always there (an idle panel keeps
the room, so nothing below jumps when a fill starts), says the same stage with its details and
the time so far. Both are drawn from one report in one tick, so they never disagree.
"""

from __future__ import annotations

import time

from PySide6 import QtCore, QtGui, QtWidgets

STAGE_WORDS = 40  # the bar's label: the stage's first words, at most this many characters


def stage_of(message: str) -> str:
    """The stage a progress message is in: its words before the details ("testing prior")."""
    stage = message.partition(": ")[0].partition(" near ")[0].partition(" (")[0].strip()
    if len(stage) > STAGE_WORDS:
        stage = stage[: STAGE_WORDS - 1].rstrip() + "…"
    return stage


class StageLine(QtWidgets.QWidget):
    """Two lines of text that only repaint when they change.

    A QLabel asks the window to lay itself out again on every new text; at several updates a
    second that relayout (timeline, 3-D view, docks) is what kept the GUI thread busy."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._text = ""
        self.setSizePolicy(QtWidgets.QSizePolicy.Policy.Ignored, QtWidgets.QSizePolicy.Policy.Fixed)
        self.setFixedHeight(2 * self.fontMetrics().lineSpacing() + 4)

    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:
        if text != self._text:
            self._text = text
            self.setToolTip(text)
            self.update()

    def paintEvent(self, _ev) -> None:
        p = QtGui.QPainter(self)
        # between the text and the window's colour: read as a note, yet legible
        pal = self.palette()
        text = pal.color(QtGui.QPalette.ColorRole.WindowText)
        back = pal.color(QtGui.QPalette.ColorRole.Window)
        a, b = (text.redF(), text.greenF(), text.blueF()), (back.redF(), back.greenF(), back.blueF())
        p.setPen(QtGui.QColor.fromRgbF(*(0.7 * x + 0.3 * y for x, y in zip(a, b))))
        flags = QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignTop | QtCore.Qt.TextFlag.TextWordWrap
        p.drawText(self.rect().adjusted(2, 0, -2, 0), int(flags), self._text)
        p.end()


class FillActions(QtWidgets.QWidget):
    """Fill selected, Fill all pending, the progress bar, Cancel and the stage line."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.fill_btn = QtWidgets.QPushButton("Fill selected (F)")
        self.fill_all_btn = QtWidgets.QPushButton("Fill all pending")
        self.fill_all_btn.setToolTip(
            "fills every gap that has no candidate yet; Edit > Fill all again refills waiting candidates too"
        )
        self.progress = QtWidgets.QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setTextVisible(True)
        self.progress.setFormat("idle")
        self.progress.setValue(0)  # a reset bar (value -1) shows no text at all
        self.cancel_btn = QtWidgets.QPushButton("Cancel")
        self.cancel_btn.setEnabled(False)
        # the stage in words under the bar, with the time it has been running: it moves at
        # least four times a second, so a long step never looks like a hang
        self.stage = StageLine()
        self._since = 0.0
        self._message = ""
        self._fraction = 0.0
        self.idle_text = ""  # what F would do now, on the stage line while no fill runs
        self.ticker = QtCore.QTimer(self)
        self.ticker.setInterval(250)
        self.ticker.timeout.connect(self._tick)
        buttons = QtWidgets.QHBoxLayout()
        buttons.setSpacing(4)
        buttons.addWidget(self.fill_btn, 1)
        buttons.addWidget(self.fill_all_btn, 1)
        prog = QtWidgets.QHBoxLayout()
        prog.setSpacing(4)
        prog.addWidget(self.progress, 1)
        prog.addWidget(self.cancel_btn)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 2)
        lay.setSpacing(3)
        lay.addLayout(buttons)
        lay.addLayout(prog)
        lay.addWidget(self.stage)
        self.setSizePolicy(QtWidgets.QSizePolicy.Policy.Preferred, QtWidgets.QSizePolicy.Policy.Fixed)

    def set_busy(self, busy: bool) -> None:
        self.cancel_btn.setEnabled(busy)
        self.cancel_btn.setText("Cancel")
        self.progress.setValue(0)
        if busy:
            self.progress.setFormat("filling… %p%")
            self._since, self._message, self._fraction = time.monotonic(), "starting", 0.0
            self.ticker.start()
            self._tick()
        else:
            self.progress.setFormat("idle")
            self.ticker.stop()
            self.stage.setText(self.idle_text)

    def set_idle_text(self, text: str) -> None:
        """The stage line's words while no fill runs (what F would fill, and with what)."""
        self.idle_text = text
        if not self.ticker.isActive():
            self.stage.setText(text)

    def show_progress(self, fraction: float, message: str) -> None:
        """Keep the newest report; the ticker shows it (four times a second, with the time so
        far): every repaint of the panel costs a composite of the whole window, GL view and all."""
        if self.cancelling:
            return  # the bar says "cancelling…" until the fill has stopped
        self._fraction, self._message = fraction, message

    @property
    def cancelling(self) -> bool:
        return not self.cancel_btn.isEnabled() and self.cancel_btn.text() != "Cancel"

    def show_cancelling(self) -> None:
        """Cancel was pressed: say so at once, until the fill reports that it stopped."""
        self.cancel_btn.setEnabled(False)
        self.cancel_btn.setText("Cancelling…")
        self.progress.setFormat("cancelling…")
        self._message = "cancelling…"
        self._tick()

    def _tick(self) -> None:
        if not self.ticker.isActive():
            return
        message = self._message
        if not self.cancelling:
            # the bar names the stage ("testing prior"), the line under it the same with its details
            stage = stage_of(message)
            self.progress.setFormat(f"{stage} %p%" if stage else "%p%")
            self.progress.setValue(int(1000 * min(max(self._fraction, 0.0), 1.0)))
        self.stage.setText(f"{message} ({time.monotonic() - self._since:.1f} s)")
