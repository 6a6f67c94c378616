"""The review aids around the selected gap (a main-window mixin): the candidate box (A/B, what
made them, load their settings), switching A/B, the 3-D trail and a click on a marker, the
file's events on the timeline, and the first-use hint.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6 import QtCore

from mocapfill_gui.core.events import take_events
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import METHODS
from mocapfill_gui.gui.panels.candidate_box import CandidateBox
from mocapfill_gui.gui.panels.fill_panel import WEIGHTS
from mocapfill_gui.gui.panels.overlays import BusyOverlay, FirstUseHint
from mocapfill_gui.gui.timeline.events import EventMarks
from mocapfill_gui.gui.view3d.panel import View3DPanel
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, SwapCandidates

TRAIL_MARGIN_S = 0.3  # data shown each side of the gap in the 3-D trail


class ReviewTools:
    def _build_review_tools(self) -> None:
        self.view3d_panel = View3DPanel(self.view3d)
        self.candidate_box = CandidateBox()
        self.event_marks = EventMarks(self.timeline)
        self.busy = BusyOverlay(self, self.split)
        self.hint = FirstUseHint(self, self.timeline)

    def _connect_review_tools(self) -> None:
        self.view3d.marker_clicked.connect(self._marker_clicked)
        self.view3d_panel.trail.toggled.connect(lambda _on: self._update_trail())
        self.candidate_box.load_requested.connect(self.load_candidate_settings)
        self.candidate_box.switch_requested.connect(self.switch_candidate)
        p = self.fill_panel
        for sig in (p.k.valueChanged, p.own_take.toggled, p.method.currentTextChanged, p.donors.itemSelectionChanged):
            sig.connect(lambda *_: self._update_candidate_box())
        for name in WEIGHTS:
            getattr(p, name).changed.connect(lambda *_: self._update_candidate_box())

    def _review_tools_for_take(self, take) -> None:
        layout = getattr(take, "layout", None)  # a take built in memory has no file, so no events
        events = take_events(layout, take.rate, take.first_frame) if layout is not None else []
        self.event_marks.set_events(events, take.n_frames, take.first_frame, take.rate)
        self.hint.offer(self.settings)
        self._update_candidate_box()
        QtCore.QTimer.singleShot(0, self._fit_all)

    def _review_tools_for_selection(self) -> None:
        self._update_trail()
        self._update_candidate_box()
        self._say_local_tests()

    # -- the selected fill's local tests on the curves -----------------------------------
    def show_local_tests(self, on: bool) -> None:
        """T: the selected fill's local tests over the real data on the curves (``curves.evidence``)."""
        self.curves.show_tests(on)
        self._say_local_tests()

    def _say_local_tests(self) -> None:
        """Why the overlay shows nothing for this gap, in the status line and the toggle's tooltip."""
        tip = (
            "Show the selected fill's local tests on the curves (T): its method on nearby visible data hidden on "
            "purpose, dashed over the real trajectory, each with its error"
        )
        why = self.curves.tests.why[1] if self.curves.tests.on and self.selected is not None else ""
        if why:
            self.statusBar().showMessage(why, 10000)
            tip += f"\n\nNow: {why}"
        self.tests_action.setToolTip(tip)

    # -- candidate box and A/B ---------------------------------------------------------
    def _update_candidate_box(self) -> None:
        if self.session is None or self.selected is None:
            self.candidate_box.show_entry(None)
            return
        try:
            panel = provenance.from_options(self.fill_panel.options(self.prior, self.label_map))
        except (TypeError, ValueError):
            panel = None
        self.candidate_box.show_entry(self.session.entry(self.selected), self.fill_context().to_mm, panel)

    def switch_candidate(self) -> bool:
        """B: the selected gaps' other candidates become the ones under review (one undoable step)."""
        if self.session is None or self.selected is None:
            return False
        gaps = self.session.with_previous(self.target_gaps())
        if not gaps:
            self.statusBar().showMessage(
                "no other candidate to switch to: refill the gap (F) and the current one is kept as B", 6000
            )
            return False
        done = self._push(lambda: SwapCandidates(self.session, gaps))
        if done:
            e = self.session.entry(self.selected)
            words = provenance.describe(e.candidate, self.fill_context().to_mm, request=e.request)
            self.statusBar().showMessage(f"now under review: {words} (decide again: A or R)", 8000)
        return done

    def load_candidate_settings(self, which: str = "A") -> bool:
        """Put the settings that made the selected gap's candidate A (or B) into the fill panel."""
        e = self.session.entry(self.selected) if self.session is not None and self.selected else None
        c = (e.candidate if which == "A" else e.previous) if e is not None else None
        if c is None or e is None:
            return False
        request = e.request if which == "A" else e.previous_request
        s = provenance.settings_of(c, request)
        if s.method not in METHODS:
            self.statusBar().showMessage(f"{c.method}: not a method this version offers", 6000)
            return False
        p = self.fill_panel
        p.method.setCurrentText(s.method)
        if s.k is not None:
            p.k.setValue(s.k)
        for name in WEIGHTS:
            v = getattr(s, name)
            if v is not None:
                getattr(p, name).set_value(v)
        if s.self_prior is not None:
            p.own_take.setChecked(s.self_prior)
        for i in range(p.donors.count()):
            item = p.donors.item(i)
            item.setSelected(item.data(QtCore.Qt.UserRole) in s.donors)
        note = ""
        if s.prior is not None and list(s.prior) != list(self.prior or []):
            missing = [q for q in s.prior if not Path(q).exists()]
            if missing:
                note = f"; its prior {Path(missing[0]).name} is not there any more, the prior stays as it was"
            else:
                if tuple(s.label_map) != tuple(self.label_map):
                    self.label_map = tuple(s.label_map)
                self.set_prior(list(s.prior) or None)
        words = provenance.describe(c, request=request)
        self.statusBar().showMessage(f"loaded {which}'s settings: {words}{note}", 8000)
        self._update_candidate_box()
        return True

    # -- 3-D: trail, click ---------------------------------------------------------------
    def _trail_gaps(self) -> list[Gap]:
        """The selected gap and those selected with it that overlap it in time."""
        g = self.selected
        if g is None:
            return []
        picked = list(getattr(self, "selection", None) or self.table.selected_gaps() or [g])
        return [g] + [h for h in picked if h != g and h.start < g.stop and g.start < h.stop]

    def _update_trail(self) -> None:
        v = self.view3d
        gaps = self._trail_gaps()
        if self.session is None or not gaps or not self.view3d_panel.trail.isChecked():
            v.set_trail(None)
            return
        margin = max(int(round(TRAIL_MARGIN_S * self.take.rate)), 5)
        lo = min(g.start for g in gaps) - margin
        hi = max(g.stop for g in gaps) + margin
        markers = {g.marker for g in gaps}
        others: dict[int, list[tuple[int, np.ndarray]]] = {}
        for g in self.session.gaps:
            e = self.session.entries[g]
            if (
                g.marker in markers
                and g.start < hi
                and lo < g.stop
                and e.previous is not None
                and e.candidate is not None
            ):
                others.setdefault(g.marker, []).append((g.start, e.previous.values))
        v.set_trail((lo, hi), others)

    def _marker_clicked(self, marker: int) -> None:
        """A click on a marker in 3-D: review its gap at the playhead, else show its curves."""
        if self.session is None:
            return
        frame = self.playback.frame
        here = [g for g in self.session.gaps if g.marker == marker and g.start <= frame < g.stop]
        if here:
            self.select_gap(here[0])
            return
        mine = [g for g in self.session.gaps if g.marker == marker]
        label = self.session.labels[marker]
        self.view3d.set_selected_marker(marker)
        self.curves.gap = None
        self.curves.marker = marker
        self.curves.refresh()
        if mine:
            near = min(mine, key=lambda g: min(abs(g.start - frame), abs(g.stop - 1 - frame)))
            text = f"{label}: no gap at this frame; its nearest is {self.session.frames_text(near)} (N/P or click it)"
        else:
            text = f"{label}: no gap in this take"
        self.statusBar().showMessage(text, 8000)

    def _review_tools_changed(self, gaps: list[Gap]) -> None:
        """After a change of the session: a first decision means the technician knows the steps."""
        self._review_tools_for_selection()
        if self.hint.isVisible() and any(self.session.entries[g].decision is not None for g in gaps):
            self.hint.dismiss()

    def _fill_kinds(self, gaps: list[Gap]) -> None:
        """Per sample, whether the shown value is a candidate or an accepted fill (3-D colours)."""
        for g in gaps:
            e = self.session.entry(g)
            kind = {CANDIDATE: 1, ACCEPTED: 2}.get(e.state, 0) if e.candidate is not None else 0
            self.fill_kind[g.start : g.stop, g.marker] = kind
