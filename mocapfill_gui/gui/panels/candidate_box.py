"""Which candidate is on screen: its method and settings, the other one (B), and the way back.

After an undo, a switch or a restore, the fill panel's knobs may say something else than the
settings that made the candidate under review; this box says what made it (A) and what made
the other candidate kept for the gap (B), where the panel differs, and offers to load either
one's settings into the panel or to make B the candidate under review.

The box keeps one height whatever it says (two lines for A, two for B, one for the
differences, elided with the whole text in the tooltip), so the controls below it never move
under the pointer. Why a gap could not be filled is one sentence; "details" gives the rest.
"""

from __future__ import annotations

import html

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.engine import METHODS, GapFill
from mocapfill_gui.gui.panels.elided import ElidedLabel
from mocapfill_gui.gui.style import OTHER_COLOUR, STATE_COLOURS, WARN
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import CANDIDATE, GapEntry


def _tag(letter: str, rgb) -> str:
    return f"<b style='color: rgb{tuple(rgb)}'>{letter}</b>"


def first_sentence(text: str) -> str:
    """The reason in one sentence: up to its first bracket, semicolon or full stop."""
    cut = len(text)
    for mark in (" (", "; ", ". ", ": "):
        i = text.find(mark)
        if 0 < i < cut:
            cut = i
    return text[:cut].rstrip(" .")


class CandidateBox(QtWidgets.QFrame):
    load_requested = QtCore.Signal(str)  # "A" or "B": put that candidate's settings in the panel
    switch_requested = QtCore.Signal()
    details_requested = QtCore.Signal(str)  # the whole reason a gap could not be filled
    fragment_requested = QtCore.Signal()  # take the unlabelled fragment that fits the gap

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setFrameShape(QtWidgets.QFrame.Shape.StyledPanel)
        self.setToolTip("the candidate under review (A) and the other one kept for this gap (B)")
        self.fragment = QtWidgets.QLabel("")  # an unlabelled fragment that fits the gap: its first candidate
        self.fragment.setWordWrap(True)
        self.take_fragment = QtWidgets.QPushButton("Take fragment")
        self.take_fragment.setToolTip(
            "label the fragment as this marker: its recorded samples (residuals as the file has them) "
            "beat any fill (undoable; the gap closes)"
        )
        self.take_fragment.clicked.connect(self.fragment_requested)
        self.a = QtWidgets.QLabel("select a gap")
        self.b = QtWidgets.QLabel("")
        self.b_words = ("", "")  # B's tag and its words: one line, elided to the box's width
        self.a_words = ("", "", "")  # A's tag, its words and what its range rests on: a line each, elided
        self.note = ""  # the whole reason the gap under review has no fill ("" none)
        lines = self.fontMetrics().lineSpacing()
        for lab in (self.a, self.b):
            lab.setWordWrap(lab is self.a)
            lab.setTextFormat(QtCore.Qt.TextFormat.RichText)
            flags = QtCore.Qt.TextInteractionFlag
            lab.setTextInteractionFlags(flags.TextSelectableByMouse | flags.LinksAccessibleByMouse)
            lab.setAlignment(QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignTop)
            lab.setFixedHeight((2 if lab is self.a else 1) * lines + 2)  # one height, whatever it says
            lab.setSizePolicy(QtWidgets.QSizePolicy.Policy.Ignored, QtWidgets.QSizePolicy.Policy.Fixed)
        self.a.linkActivated.connect(lambda _href: self.details_requested.emit(self.note))
        self.diff = ElidedLabel("")  # always there, empty when the panel says what A was made with
        self.diff.setStyleSheet(f"color: {WARN};")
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
        first = QtWidgets.QHBoxLayout()
        first.setContentsMargins(0, 0, 0, 0)
        first.addWidget(self.fragment, 1)
        first.addWidget(self.take_fragment)
        lay.addLayout(first)
        lay.addWidget(self.a)
        lay.addWidget(self.b)
        lay.addWidget(self.diff)
        lay.addLayout(buttons)
        self.show_entry(None)
        self.show_fragment("")

    def show_fragment(self, text: str) -> None:
        """The gap's first candidate when an unlabelled fragment fits it ("from unlabelled *3, frames …")."""
        self.fragment.setText(f"<b>1st</b> {text}" if text else "")
        self.fragment.setVisible(bool(text))
        self.take_fragment.setVisible(bool(text))

    def show_entry(self, entry: GapEntry | None, to_mm: float = 1.0, panel: provenance.Settings | None = None) -> None:
        """``entry`` of the gap under review (None: nothing selected); ``panel``: the panel's settings."""
        c = entry.candidate if entry is not None else None
        prev = entry.previous if entry is not None and c is not None else None
        a_colour = (
            STATE_COLOURS[CANDIDATE] if entry is None else STATE_COLOURS.get(entry.state, STATE_COLOURS[CANDIDATE])
        )
        if c is not None or entry is None:
            self.note = ""
        self.a_words = ("", "", "")
        if entry is None:
            self.a.setText("Select a gap to see the method and settings of its fill.")
            self.a.setToolTip("")
        elif c is None:
            self.note = entry.note or ""
            if self.note:
                self.a.setText(f"Not filled: {html.escape(first_sentence(self.note))}. <a href='details'>details</a>")
                self.a.setToolTip(f"not filled: {self.note}")
            else:
                self.a.setText("No candidate yet: F fills it with the panel's settings.")
                self.a.setToolTip("")
        else:
            a_words = provenance.describe(c, to_mm, compact=True, request=entry.request)
            self.a_words = (_tag("A", a_colour), f"{entry.state}: {a_words}", _basis(c, to_mm))
            self._show_a()
            a_tip = provenance.describe(c, to_mm, request=entry.request)
            self.a.setToolTip(f"A, under review ({entry.state}): {a_tip}")
        b_req = entry.previous_request if entry is not None else None
        if prev is not None:
            self.b_words = (_tag("B", OTHER_COLOUR), provenance.describe(prev, to_mm, compact=True, request=b_req))
        else:
            self.b_words = ("", "B: none yet; a refill keeps A to compare" if c else "")
        self._show_b()
        b_tip = f"B, kept to compare: {provenance.describe(prev, to_mm, request=b_req)}" if prev is not None else ""
        self.b.setToolTip(b_tip)
        a_req = entry.request if entry is not None else None
        diffs = provenance.differences(provenance.settings_of(c, a_req), panel) if c is not None and panel else []
        self.diff.setText("The panel differs from A: " + "; ".join(diffs) if diffs else "")
        self.load_a.setEnabled(c is not None and _loadable(c, a_req))
        self.load_b.setEnabled(prev is not None and _loadable(prev, b_req))
        self.switch.setEnabled(prev is not None)

    def _show_a(self) -> None:
        """A's words on its first line and what its range rests on on the second, each elided to
        the box's width (the whole in the tooltip): wrapped, the words pushed the basis out of the box."""
        tag, words, basis = self.a_words
        if not words:
            return
        fm, width = self.a.fontMetrics(), self.a.contentsRect().width()
        elide = QtCore.Qt.TextElideMode.ElideRight
        first = html.escape(fm.elidedText(words, elide, max(width - fm.horizontalAdvance("A ") - 4, 40)))
        text = f"{tag} {first}"
        if basis:
            shown = html.escape(fm.elidedText(basis, elide, max(width - 4, 40)))
            text += f"<br><span style='color: gray'>{shown}</span>"
        self.a.setText(text)

    def _show_b(self) -> None:
        tag, words = self.b_words
        if not words:
            self.b.setText("")
            return
        fm = self.b.fontMetrics()
        room = max(self.b.contentsRect().width() - (fm.horizontalAdvance("B ") if tag else 0) - 4, 40)
        shown = html.escape(fm.elidedText(words, QtCore.Qt.TextElideMode.ElideRight, room))
        self.b.setText(f"{tag} {shown}" if tag else f"<span style='color: gray'>{shown}</span>")

    def resizeEvent(self, ev) -> None:
        super().resizeEvent(ev)
        self._show_a()
        self._show_b()


def _basis(c: GapFill, to_mm: float) -> str:
    """The line under A: its range, what the range rests on, and its group's range when it has one."""
    r = c.error_range
    if r is None:
        return ""
    group = f"; its group of {r.group_size}: {r.group.short(to_mm)} mm" if r.group is not None else ""
    return f"error {r.marker.short(to_mm)} mm: {r.marker.basis}{group}"  # the numbers first: never elided


def _loadable(c: GapFill, request: provenance.Settings | None) -> bool:
    return provenance.settings_of(c, request).method in METHODS
