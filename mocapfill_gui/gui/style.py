"""The palette: every colour and style sheet the views share, so one change re-colours them all.

A review state has one colour wherever it shows (timeline, gap table, curves, 3-D view, the
candidate box); the other candidate (B) is violet everywhere; the neighbour poses are teal; the
check's findings are cyan, each kind with its own glyph.
Colours are 0-255 RGB tuples for Qt and pyqtgraph, 0-1 RGBA tuples for the GL view.
"""

from __future__ import annotations

from mocapfill_gui.review.session import State

RGB = tuple[int, int, int]
RGBA = tuple[float, float, float, float]

# -- review states -------------------------------------------------------------------------
STATE_COLOURS: dict[str, RGB] = {
    State.UNFILLED: (225, 70, 70),
    State.CANDIDATE: (245, 175, 40),
    State.ACCEPTED: (70, 200, 100),
    State.REJECTED: (140, 140, 155),
}
OTHER_COLOUR: RGB = (200, 115, 255)  # the other candidate (B), as in the 3-D view
# findings (swaps, spikes, fragments, hand cuts): their own colour, apart from the states' and B's;
# their state shows in the outline's line (dashed waiting, solid accepted, dotted rejected)
FINDING_COLOUR: RGB = (80, 225, 240)
# each kind's glyph: the timeline's pyqtgraph symbol and the table's character
FINDING_GLYPHS: dict[str, tuple[str, str]] = {
    "swap": ("d", "\u25c6"),  # diamond
    "spike": ("t1", "\u25b2"),  # triangle
    "fragment": ("o", "\u25cf"),  # disc
    "cut": ("x", "\u2716"),  # cross
}
STRETCH_COLOUR: RGB = (250, 250, 250)  # frames of markers picked on the timeline for a hand cut
NO_DATA_COLOUR: RGB = (110, 110, 125)  # a marker never seen in the take: nothing to fill from
# one colour per subject, in the order of their first marker: light on the dark views
SUBJECT_COLOURS: list[RGB] = [(120, 180, 255), (255, 140, 190), (150, 230, 140), (250, 210, 110), (200, 160, 255)]


def subject_colour(i: int) -> RGB:
    return SUBJECT_COLOURS[i % len(SUBJECT_COLOURS)]


def rgba(rgb: RGB, alpha: float = 1.0) -> RGBA:
    """A 0-255 colour as the GL view takes it."""
    return (rgb[0] / 255, rgb[1] / 255, rgb[2] / 255, alpha)


# -- the dark plots (timeline, curves) -------------------------------------------------------
PLOT_BACKGROUND: RGB = (30, 30, 36)
CURSOR: RGB = (235, 235, 235)  # the playhead line
LABEL_COLOUR: RGB = (215, 215, 228)  # marker names beside the timeline rows
AXIS_COLOURS: tuple[RGB, RGB, RGB] = ((235, 105, 105), (95, 200, 235), (175, 145, 250))  # x, y, z: not fill colours
DATA_PEN: RGB = (200, 200, 210)  # speed and acceleration of the data
TEST_COLOUR: RGB = (250, 250, 250)  # local tests: none of the axis, state or B colours
EVENT_COLOURS: dict[str, RGB] = {"left": (255, 150, 190), "right": (130, 200, 255), "": (225, 225, 150)}

# -- the 3-D view ----------------------------------------------------------------------------
VISIBLE: RGBA = (0.85, 0.88, 0.95, 1.0)
CANDIDATE_RGBA: RGBA = rgba(STATE_COLOURS[State.CANDIDATE])
ACCEPTED_RGBA: RGBA = rgba(STATE_COLOURS[State.ACCEPTED])
OTHER_RGBA: RGBA = (0.78, 0.45, 1.0, 1.0)  # the gap's other candidate (B)
STICK: RGBA = (0.65, 0.7, 0.8, 0.9)
NEIGHBOUR: RGBA = (0.3, 0.82, 0.86, 0.55)  # teal: apart from the actor, the fills and the actors' colours
SELECTED: RGBA = (1.0, 1.0, 0.35, 0.55)
BONE_BAD: RGB = (255, 40, 40)  # a filled stick off its median length: a bone stretched or shrunk
BONE_BAD_RGBA: RGBA = rgba(BONE_BAD)

# -- the gap table's quality light -----------------------------------------------------------
QUALITY_COLOURS: dict[str, RGB] = {"green": (60, 180, 75), "amber": (240, 170, 40), "red": (220, 60, 50)}

# -- text and notes --------------------------------------------------------------------------
WARN = "rgb(230, 170, 60)"  # a line that needs the technician's eye (prior note, candidate box)
HINT_TEXT = "rgb(150, 150, 165)"
LOCK_BADGE = "QLabel { color: white; background: #b03020; padding: 0 6px; font-weight: 600 }"
LEGEND = "QLabel { color: rgb(215, 215, 225); background: rgba(30, 31, 38, 170); padding: 2px 5px; }"
BUSY_NOTE = ("rgba(24, 25, 31, 225)", "rgb(90, 92, 105)", "rgb(225, 225, 235)")  # background, border, text
HINT_NOTE = ("rgba(40, 52, 78, 235)", "rgb(110, 140, 200)", "rgb(232, 236, 245)")
