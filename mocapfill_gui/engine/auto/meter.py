"""Auto's progress bar: the cost of the work done over the cost planned, summed over stages.

Stages run at once (the prior fills the real gaps on its own thread while the second process's
classic results come in), so a stage's share is not a fixed stretch of the bar: each stage's own
progress moves it, whichever finished first.
"""

from __future__ import annotations

import threading

from mocapfill_gui.engine.api import Progress


class Stage:
    """One stage's share of the bar (a ``Progress``): what it reports counts as that part of its
    cost done; ``end()`` counts the rest, for work that returns without saying 1.0."""

    def __init__(self, meter: Meter, cost: float, words: str):
        self.meter, self.cost, self.words, self.reached = meter, cost, words, 0.0

    def __call__(self, fraction: float, message: str) -> None:
        self.meter.advance(self, min(max(float(fraction), 0.0), 1.0), message)

    def end(self) -> None:
        self.meter.advance(self, 1.0, None)


class Meter:
    """Overall progress as the cost of the work done, summed over the stages: stages run at once
    (the prior on its thread while the second process's classic results come in), and each
    one's progress moves the bar; the plan may shrink (the bar then jumps ahead), never grow."""

    def __init__(self, progress: Progress, total: float):
        self.progress, self.total = progress, max(total, 1e-9)
        self.planned = 0.0  # the cost of the stages begun
        self.reached = 0.0  # the cost done, over every stage
        self.shown, self.words = 0.0, ""
        self.lock = threading.Lock()  # the prior's thread reports too (``schedule``)

    def stage(self, cost: float, words: str) -> Stage:
        with self.lock:
            self.planned += cost
        return Stage(self, cost, words)

    def advance(self, st: Stage, fraction: float, message: str | None) -> None:
        with self.lock:
            if fraction > st.reached:
                self.reached += st.cost * (fraction - st.reached)
                st.reached = fraction
            if message is not None:
                self.words = f"{st.words}{message}" if message else st.words.rstrip(": ")
            self.shown = max(self.shown, min(self.reached / self.total, 1.0))  # never backwards
            self.progress(self.shown, self.words)

    def shrink(self, remaining: float) -> None:
        with self.lock:
            self.total = max(min(self.total, self.planned + remaining), self.planned, 1e-9)

    def say_waiting(self, words: str) -> None:
        """Still busy elsewhere (the helper process): the bar stays, the words say on what."""
        with self.lock:
            self.words = words
            self.progress(self.shown, words)
