"""The local tests behind the selected fill, over the real trajectory on its x/y/z curves.

Auto (and a linear, spline or pattern fill's own estimate) hid the gap's marker in nearby
visible stretches and filled them the same way; the fill carries those test fills
(``GapFill.evidence``). Drawn dashed in white, each with the real sample before and after it
(as the fills are), over the real trajectory there, with the stretch's RMS error in mm above
it: the technician sees how wrong this method was here. A key line under the plots names the
colour and the method; a fill with no tests says why there, instead of drawing nothing.
"""

from __future__ import annotations

import html

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import Evidence, GapFill
from mocapfill_gui.gui.style import PLOT_BACKGROUND, TEST_COLOUR

HOLD_OUT_METHODS = ("linear", "spline", "pattern")  # explicit methods whose estimate is a hold-out
MARGIN = 30  # frames of data shown beyond the outermost test when the view widens to show them


def why_none(fill: GapFill | None) -> tuple[str, str]:
    """(short, full) reason this fill shows no local tests; ("", "") when it has some."""
    if fill is None:
        return "no fill", "the selected gap has no fill yet: fill it (F) with auto to see its local tests"
    ev = fill.evidence
    if ev is not None and ev.tests:
        return "", ""
    if ev is not None:
        return "none for this fill", f"no local tests for this fill: {ev.note}"
    method = fill.method
    if fill.ref.by_auto or fill.ref.chosen in HOLD_OUT_METHODS:
        return (
            "not kept (older autosave)",
            f"this {method} fill was saved by an older mocapfill, which did not keep its local tests: "
            "refill the gap (F) to see them",
        )
    basis = fill.quality_basis or "not a local test"
    return (
        f"{method} runs none",
        f"{method} runs no local tests (its estimate: {basis}); fill with auto to see the tests it compares",
    )


class LocalTests:
    """The overlay on a ``CurvesPanel``'s x/y/z plots; ``on`` is the toggle's state."""

    def __init__(self, layout: pg.GraphicsLayout, row: int, plots: list[pg.PlotItem]):
        self.plots = plots
        self.on = False
        pen = pg.mkPen(TEST_COLOUR, width=2.0, style=QtCore.Qt.PenStyle.DashLine)
        self.curves = [p.plot(pen=pen, connect="finite") for p in plots]
        self.labels: list[pg.TextItem] = []
        self.evidence: Evidence | None = None
        self.why = ("", "")
        self.frames: tuple[int, int] | None = None  # first and last frame the tests cover
        self.key = pg.LabelItem("", size="8pt", color=(225, 225, 230), justify="left")  # the legend line
        self.key_texts = ("", "")  # (full, short): the short one where the pane is narrow
        layout.addItem(self.key, row=row, col=0)
        self._show_key("", "")
        plots[0].getViewBox().sigYRangeChanged.connect(lambda *_: self._place_labels())

    def refresh(
        self, positions: np.ndarray, gap: Gap | None, fill: GapFill | None, to_mm: float, first_frame: int = 0
    ) -> None:
        """Draw ``fill``'s tests of ``gap``'s marker (nothing while the toggle is off);
        ``first_frame``: the file's number of frame 0, for the tooltips."""
        self._clear()
        if not self.on or gap is None:
            return
        self.why = why_none(fill)
        ev = fill.evidence if fill is not None else None
        if self.why[0] or ev is None:
            self._show_key(f"local tests: {self.why[0]}", f"local tests: {self.why[0]}")
            return
        self.evidence = ev
        xs, ys = [], []
        F = positions.shape[0]
        font = QtGui.QFont()
        font.setPointSizeF(8.0)
        for t in ev.tests:
            a, b = max(t.start - 1, 0), min(t.stop + 1, F)
            seg = positions[a:b, gap.marker].astype(float)
            seg[t.start - a : t.start - a + (t.stop - t.start)] = t.values
            xs += [np.arange(a, b, dtype=float), np.array([np.nan])]
            ys += [seg, np.full((1, 3), np.nan)]
            label = pg.TextItem(
                f"{t.error * to_mm:.1f} mm", TEST_COLOUR, anchor=(0.5, 0.0), fill=(*PLOT_BACKGROUND, 210)
            )
            frames = f"{first_frame + t.start}..{first_frame + t.stop - 1}"
            label.setFont(font)
            label.setToolTip(f"{t.where}: frames {frames} hidden and filled, RMS error {t.error * to_mm:.1f} mm")
            label.setPos((t.start + t.stop - 1) / 2, 0.0)
            self.plots[0].addItem(label, ignoreBounds=True)
            self.labels.append(label)
        x, y = np.concatenate(xs), np.concatenate(ys) * to_mm  # the curves show mm
        for i, c in enumerate(self.curves):
            c.setData(x, y[:, i])
        self.frames = (min(t.start for t in ev.tests), max(t.stop for t in ev.tests) - 1)
        errors = ", ".join(f"{t.error * to_mm:.1f}" for t in sorted(ev.tests, key=lambda t: t.start))  # as drawn
        full = f"white dashed: local tests of {ev.method} · RMS error {errors} mm"
        self._show_key(full, f"white dashed: local tests · {errors} mm")
        self._place_labels()

    def view_range(self, lo: float, hi: float) -> tuple[float, float]:
        """The frames to show: ``lo..hi`` widened to the drawn tests."""
        if self.frames is None:
            return lo, hi
        return min(lo, self.frames[0] - MARGIN), max(hi, self.frames[1] + MARGIN)

    def _place_labels(self) -> None:
        """The error labels hang from the top of the x plot, over their stretch."""
        if not self.labels:
            return
        top = self.plots[0].getViewBox().viewRange()[1][1]
        for label in self.labels:
            label.setPos(label.pos().x(), top)

    def _show_key(self, full: str, short: str) -> None:
        """The key line under the plots (no room taken while the overlay is off)."""
        self.key_texts = (full, short)
        self.fit_key()

    def fit_key(self) -> None:
        full, short = self.key_texts
        if not full:
            self.key.setText("")
            self.key.setMaximumHeight(0)
            self.key.hide()
            return
        font = QtGui.QFont()
        font.setPointSizeF(8.0)
        fm = QtGui.QFontMetrics(font)
        room = max(int(self.plots[0].getViewBox().width()) + 15, 80)  # the key starts under the axis titles
        text = (
            full
            if fm.horizontalAdvance(full) <= room
            else fm.elidedText(short, QtCore.Qt.TextElideMode.ElideRight, room)
        )
        swatch = f"<span style='color: rgb{TEST_COLOUR}; font-weight: 600'>- - -</span>"
        self.key.setText(f"{swatch}&nbsp; {html.escape(text)}")
        self.key.setMinimumWidth(0)  # a long line never widens the pane
        self.key.setMaximumHeight(18)
        self.key.show()

    def _clear(self) -> None:
        self.evidence, self.frames, self.why = None, None, ("", "")
        for c in self.curves:
            c.setData([], [])
        for label in self.labels:
            self.plots[0].removeItem(label)
        self.labels = []
        self._show_key("", "")
