"""The current frame and playback (play/pause, speed, step, loop over a range) on a QTimer.

The frame lives here and only here; timeline, curves, 3-D view and status bar follow
``frame_changed``. Playback advances by wall-clock time, so a slow redraw drops frames
instead of slowing the motion down.
"""

from __future__ import annotations

import time

from PySide6 import QtCore


class Playback(QtCore.QObject):
    frame_changed = QtCore.Signal(int)
    playing_changed = QtCore.Signal(bool)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.n_frames = 0
        self.rate = 100.0
        self.frame = 0
        self.speed = 1.0
        self.loop: tuple[int, int] | None = None  # frames [a, b) to loop over
        self._timer = QtCore.QTimer(self)
        self._timer.setInterval(15)
        self._timer.timeout.connect(self._tick)
        self._t0 = 0.0
        self._f0 = 0

    def reset(self, n_frames: int, rate: float) -> None:
        self.stop()
        self.n_frames, self.rate, self.loop = int(n_frames), float(rate), None
        self.seek(0, force=True)

    @property
    def playing(self) -> bool:
        return self._timer.isActive()

    def seek(self, frame: int, force: bool = False) -> None:
        frame = int(min(max(frame, 0), max(self.n_frames - 1, 0)))
        if frame != self.frame or force:
            self.frame = frame
            self.frame_changed.emit(frame)
        if self.playing:
            self._t0, self._f0 = time.monotonic(), self.frame

    def step(self, delta: int) -> None:
        self.seek(self.frame + delta)

    def set_speed(self, speed: float) -> None:
        self._f0, self._t0 = self.frame, time.monotonic()
        self.speed = max(0.05, float(speed))

    def set_loop(self, start: int | None, stop: int | None = None) -> None:
        """Loop over frames [start, stop); ``start`` None: no loop (``stop`` None: to the end)."""
        end = self.n_frames if stop is None else min(self.n_frames, int(stop))
        self.loop = None if start is None else (max(0, int(start)), end)

    def play(self) -> None:
        if self.n_frames <= 1 or self.playing:
            return
        if self.loop and not (self.loop[0] <= self.frame < self.loop[1]):
            self.seek(self.loop[0])
        elif not self.loop and self.frame >= self.n_frames - 1:  # at the end: play again from the start
            self.seek(0)
        self._t0, self._f0 = time.monotonic(), self.frame
        self._timer.start()
        self.playing_changed.emit(True)

    def stop(self) -> None:
        if self.playing:
            self._timer.stop()
            self.playing_changed.emit(False)

    def toggle(self) -> None:
        self.stop() if self.playing else self.play()

    def _tick(self) -> None:
        advanced = int((time.monotonic() - self._t0) * self.rate * self.speed)
        frame = self._f0 + advanced
        a, b = self.loop if self.loop else (0, self.n_frames)
        if frame >= b:
            if self.loop is None:
                self.seek(b - 1)
                self.stop()
                return
            frame = a + (frame - a) % max(b - a, 1)
            self._t0, self._f0 = time.monotonic(), frame
        if frame != self.frame:
            self.frame = frame
            self.frame_changed.emit(frame)
