"""The other candidate of the marker's gaps (B, the one a refill replaced) on its x/y/z curves.

Drawn dashed in violet beside the candidate under review (orange or green), each with its
border samples, so the two fills can be compared where they differ and where they join.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore

from mocapfill_gui.gui.style import OTHER_COLOUR
from mocapfill_gui.review.session import ReviewSession


class OtherCandidates:
    def __init__(self, plots: list[pg.PlotItem]):
        self.curves = [
            p.plot(pen=pg.mkPen(OTHER_COLOUR, width=2.0, style=QtCore.Qt.PenStyle.DashLine), connect="finite")
            for p in plots
        ]
        self.shown = 0  # gaps whose B candidate is drawn

    def refresh(self, positions: np.ndarray, marker: int, session: ReviewSession, to_mm: float = 1.0) -> None:
        """``to_mm``: the curves show millimetres, ``positions`` are in the take's unit."""
        xs, ys = [], []
        F = positions.shape[0]
        self.shown = 0
        for g in session.gaps:
            e = session.entry(g)
            if g.marker != marker or e.previous is None or e.candidate is None:
                continue
            a, b = max(g.start - 1, 0), min(g.stop + 1, F)
            seg = positions[a:b, marker].copy()
            seg[g.start - a : g.start - a + g.frames] = e.previous.values
            xs += [np.arange(a, b, dtype=float), np.array([np.nan])]
            ys += [seg, np.full((1, 3), np.nan)]
            self.shown += 1
        x = np.concatenate(xs) if xs else np.zeros(0)
        y = np.concatenate(ys) if ys else np.zeros((0, 3))
        for i, c in enumerate(self.curves):
            c.setData(x, y[:, i] * to_mm if len(y) else y)

    def clear(self) -> None:
        self.shown = 0
        for c in self.curves:
            c.setData([], [])
