"""Which candidate is on screen: its method and settings, the other one (B), and the way back.

After an undo, a switch or a restore, the fill panel's knobs may say something else than the
settings that made the candidate under review; this box says what made it (A) and what made
the other candidate kept for the gap (B), where the panel differs, and offers to load either
one's settings into the panel or to make B the candidate under review.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.engine import METHODS, GapFill
from mocapfill_gui.gui.style import OTHER_COLOUR, STATE_COLOURS, WARN
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import CANDIDATE, GapEntry


def _tag(letter: str, rgb) -> str:
    return f"<b style='color: rgb{tuple(rgb)}'>{letter}</b>"


class CandidateBox(QtWidgets.QFrame):
    load_requested = QtCore.Signal(str)  # "A" or "B": put that candidate's settings in the panel
    switch_requested = QtCore.Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setFrameShape(QtWidgets.QFrame.Shape.StyledPanel)
        self.setToolTip("the candidate under review (A) and the other one kept for this gap (B)")
        self.a = QtWidgets.QLabel("select a gap")
        self.b = QtWidgets.QLabel("")
        self.diff = QtWidgets.QLabel("")
        for lab in (self.a, self.b, self.diff):
            lab.setWordWrap(True)
            lab.setTextFormat(QtCore.Qt.TextFormat.RichText)
            lab.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.diff.setStyleSheet(f"color: {WARN};")
        self.diff.hide()
        self.load_a = QtWidgets.QPushButton("Load A's settings")
        self.load_a.setToolTip("put the method, k, weights, donors and prior that made the candidate into the panel")
        self.load_b = QtWidgets.QPushButton("Load B's")
        self.load_b.setToolTip("put the settings that made the other candidate (B) into the panel")
        self.switch = QtWidgets.QPushButton("Switch A/B (B)")
        self.switch.setToolTip("make the other candidate the one under review (undoable; its decision is cleared)")
        self.load_a.clicked.connect(lambda: self.load_requested.emit("A"))
        self.load_b.clicked.connect(lambda: self.load_requested.emit("B"))
        self.switch.clicked.connect(self.switch_requested)
        buttons = QtWidgets.QHBoxLayout()
        buttons.setContentsMargins(0, 0, 0, 0)
        for w in (self.load_a, self.load_b, self.switch):
            buttons.addWidget(w)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(6, 4, 6, 4)
        lay.setSpacing(2)
        lay.addWidget(self.a)
        lay.addWidget(self.b)
        lay.addWidget(self.diff)
        lay.addLayout(buttons)
        self.show_entry(None)

    def show_entry(self, entry: GapEntry | None, to_mm: float = 1.0, panel: provenance.Settings | None = None) -> None:
        """``entry`` of the gap under review (None: nothing selected); ``panel``: the panel's settings."""
        c = entry.candidate if entry is not None else None
        prev = entry.previous if entry is not None and c is not None else None
        a_colour = (
            STATE_COLOURS[CANDIDATE] if entry is None else STATE_COLOURS.get(entry.state, STATE_COLOURS[CANDIDATE])
        )
        if entry is None:
            self.a.setText("Select a gap to see the method and settings of its fill.")
        elif c is None:
            note = f" ({entry.note})" if entry.note else ""
            self.a.setText(f"No candidate yet{note}: F fills it with the panel's settings.")
        else:
            a_words = provenance.describe(c, to_mm, compact=True, request=entry.request)
            self.a.setText(f"{_tag('A', a_colour)} {entry.state}: {a_words}")
            a_tip = provenance.describe(c, to_mm, request=entry.request)
            self.a.setToolTip(f"A, under review ({entry.state}): {a_tip}")
        b_req = entry.previous_request if entry is not None else None
        self.b.setText(
            f"{_tag('B', OTHER_COLOUR)} {provenance.describe(prev, to_mm, compact=True, request=b_req)}"
            if prev is not None
            else ("<span style='color: gray'>B: none yet; a refill keeps A to compare</span>" if c else "")
        )
        b_tip = f"B, kept to compare: {provenance.describe(prev, to_mm, request=b_req)}" if prev is not None else ""
        self.b.setToolTip(b_tip)
        self.b.setVisible(c is not None)
        a_req = entry.request if entry is not None else None
        diffs = provenance.differences(provenance.settings_of(c, a_req), panel) if c is not None and panel else []
        self.diff.setText("The panel differs from A: " + "; ".join(diffs) if diffs else "")
        self.diff.setVisible(bool(diffs))
        self.load_a.setEnabled(c is not None and _loadable(c, a_req))
        self.load_b.setEnabled(prev is not None and _loadable(prev, b_req))
        self.switch.setEnabled(prev is not None)


def _loadable(c: GapFill, request: provenance.Settings | None) -> bool:
    return provenance.settings_of(c, request).method in METHODS
