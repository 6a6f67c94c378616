"""One plot row of the curves panel, set up as every row is: frame numbers below, its title on
the left in the unit it says (no SI prefix over the next title), the wheel and drag on time only,
y following the data in view, and long takes drawn downsampled to what is on screen.
"""

from __future__ import annotations

import pyqtgraph as pg

from mocapfill_gui.gui.frame_axis import FrameAxis


def add_curve_plot(layout: pg.GraphicsLayout, row: int, title: str, link: pg.PlotItem | None = None) -> pg.PlotItem:
    """A plot in ``row`` of ``layout``, its time axis linked to ``link``'s when one is given."""
    p = layout.addPlot(row=row, col=0, axisItems={"bottom": FrameAxis("bottom")})
    p.setMenuEnabled(False)
    p.hideButtons()
    p.setLabel("left", title)
    p.getAxis("left").setWidth(55)
    p.getAxis("left").enableAutoSIPrefix(False)  # mm stay mm: no "(x0.001)" over the next title
    p.showGrid(x=True, y=True, alpha=0.12)
    vb = p.getViewBox()
    vb.setMouseEnabled(x=True, y=False)
    vb.enableAutoRange(axis="y")
    vb.setAutoVisible(y=True)
    p.setDownsampling(auto=True, mode="peak")  # 100,000-frame takes stay fluid
    p.setClipToView(True)
    if link is not None:
        p.setXLink(link)
    return p
