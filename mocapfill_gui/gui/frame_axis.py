"""A time axis in the file's own frame numbers.

Views keep 0-based frame indices as their x coordinate; only the axis adds the file's first
frame (705 for a Qualisys take starting there), so ticks fall on round file numbers.
"""

from __future__ import annotations

import pyqtgraph as pg


class FrameAxis(pg.AxisItem):
    """Bottom axis labelled with ``offset + index`` (the file's frame numbers)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.offset = 0

    def set_offset(self, offset: int) -> None:
        self.offset = int(offset)
        self.picture = None  # drop the cached drawing
        self.update()

    def tickValues(self, minVal, maxVal, size):
        levels = super().tickValues(minVal + self.offset, maxVal + self.offset, size)
        return [(spacing, [v - self.offset for v in values]) for spacing, values in levels]

    def tickStrings(self, values, scale, spacing):
        return super().tickStrings([v + self.offset for v in values], scale, spacing)
