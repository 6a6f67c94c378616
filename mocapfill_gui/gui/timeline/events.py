"""The file's events (foot strikes, toe-offs, marks) as dashed lines across the timeline.

Each event is a line at its frame with its label at the top of the rows, coloured by its
context (left, right, general); hovering the line names it with its frame and time. A take
whose events lie outside its frames says how many in the line's tooltip of the first one.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6 import QtCore

from mocapfill_gui.core.events import Event
from mocapfill_gui.gui.style import EVENT_COLOURS, PLOT_BACKGROUND

MAX_LABELLED = 300  # beyond this many events the labels would only overlap: lines only


def event_colour(e: Event) -> tuple[int, int, int]:
    return EVENT_COLOURS.get(e.context.lower(), EVENT_COLOURS[""])


class EventMarks:
    def __init__(self, timeline):
        self.timeline = timeline
        self.lines: list[pg.InfiniteLine] = []
        self.events: list[Event] = []
        self.outside = 0

    def set_events(self, events: list[Event], n_frames: int, first_frame: int, rate: float) -> None:
        plot = self.timeline.getPlotItem()
        for line in self.lines:
            plot.removeItem(line)
        self.lines = []
        inside = [e for e in events if 0 <= e.frame < n_frames]
        self.events, self.outside = inside, len(events) - len(inside)
        for i, e in enumerate(inside):
            colour = event_colour(e)
            label = e.text if len(inside) <= MAX_LABELLED else None
            line = pg.InfiniteLine(
                e.frame,
                angle=90,
                movable=False,
                pen=pg.mkPen(colour, width=1, style=QtCore.Qt.PenStyle.DashLine),
                label=label,
                labelOpts={
                    "position": 0.97,
                    "color": colour,
                    "anchors": [(0.5, 1), (0.5, 1)],  # above its point: never cut by the axis
                    "fill": (*PLOT_BACKGROUND, 200),
                },
            )
            line.setZValue(25)
            tip = f"event {e.text}: frame {first_frame + e.frame}, {e.time_s:.3f} s"
            if e.description:
                tip += f"\n{e.description}"
            if i == 0 and self.outside:
                tip += f"\n({self.outside} more event(s) of the file lie outside this take's frames)"
            line.setToolTip(tip)
            plot.addItem(line)
            self.lines.append(line)

    def clear(self) -> None:
        self.set_events([], 0, 0, 1.0)
