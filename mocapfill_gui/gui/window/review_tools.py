"""The review aids around the selected gap: the candidate box (A/B, what made them, load their
settings), switching A/B, the 3-D trail, framing the gap and a click on a marker, the bones'
tolerance and the bone strip on the curves, the file's events on the timeline, the selected
fill's local tests on the curves, and the first-use hint.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6 import QtCore

from mocapfill_gui.core.events import take_events
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import METHODS
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.panels.bone_tolerance import ToleranceDialog
from mocapfill_gui.gui.panels.fill_panel import WEIGHTS
from mocapfill_gui.gui.window.layout import WindowLayout
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.prior_choice import PriorChoice
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.review import provenance
from mocapfill_gui.review.session import ReviewSession, SwapCandidates

TRAIL_MARGIN_S = 0.3  # data shown each side of the gap in the 3-D trail
LOCAL_TESTS_TIP = (
    "Show the selected fill's local tests on the curves (T): its method on nearby visible data hidden on "
    "purpose, dashed over the real trajectory, each with its error"
)


class ReviewTools(Part):
    def __init__(self, win: Shell, layout: WindowLayout, review: Review, priors: PriorChoice) -> None:
        super().__init__(win)
        self.layout, self.review, self.priors = layout, review, priors

    def connect(self) -> None:
        self.review.selected.append(self.for_selection)
        win = self.win
        win.view3d.marker_clicked.connect(self.marker_clicked)
        win.view3d_panel.trail.toggled.connect(lambda _on: self.update_trail())
        win.candidate_box.load_requested.connect(self.load_candidate_settings)
        win.candidate_box.switch_requested.connect(self.switch_candidate)
        win.candidate_box.details_requested.connect(self.show_unfillable)
        win.prior_changed.connect(self.update_candidate_box)  # A's prior is compared with the one in use
        p = win.fill_panel
        for sig in (p.k.valueChanged, p.own_take.toggled, p.method.currentTextChanged, p.donors.itemSelectionChanged):
            sig.connect(lambda *_: self.update_candidate_box())
        for name in WEIGHTS:
            p.weight(name).changed.connect(lambda *_: self.update_candidate_box())

    def for_take(self, take: Take) -> None:
        win = self.win
        layout = getattr(take, "layout", None)  # a take built in memory has no file, so no events
        events = take_events(layout, take.rate, take.first_frame) if layout is not None else []
        win.event_marks.set_events(events, take.n_frames, take.first_frame, take.rate)
        win.hint.offer(win.settings)
        self.update_candidate_box()
        QtCore.QTimer.singleShot(0, self.layout.fit_all)

    def for_selection(self) -> None:
        self.update_trail()
        self.win.curves.bones.show(self.win.view3d.group_markers())
        self.update_candidate_box()
        self.say_local_tests()

    def session_changed(self, gaps: list[Gap]) -> None:
        """After a change of the session: a first decision means the technician knows the steps."""
        self.for_selection()
        s = self.state.session
        if s is not None and self.win.hint.isVisible() and any(s.entries[g].decision is not None for g in gaps):
            self.win.hint.dismiss()

    # -- the selected fill's local tests on the curves -----------------------------------
    def show_local_tests(self, on: bool) -> None:
        """T: the selected fill's local tests over the real data on the curves (``curves.evidence``)."""
        self.win.curves.show_tests(on)
        self.say_local_tests()

    def say_local_tests(self) -> None:
        """Why the overlay shows nothing for this gap, in the status line and the toggle's tooltip."""
        tests = self.win.curves.tests
        why = tests.why[1] if tests.on and self.state.selected is not None else ""
        tip = LOCAL_TESTS_TIP
        if why:
            self.say(why, 10000)
            tip += f"\n\nNow: {why}"
        self.win.menu_actions.tests.setToolTip(tip)

    # -- candidate box and A/B ---------------------------------------------------------
    def update_candidate_box(self) -> None:
        st, box = self.state, self.win.candidate_box
        self.win.fill_panel.action_bar.set_idle_text(self._what_f_does())
        if st.session is None or st.selected is None:
            box.show_entry(None)
            box.show_fragment("")
            return
        box.show_fragment(fragment_text(st.session, st.selected))
        try:
            panel = provenance.from_options(self.win.fill_panel.options(st.prior.paths, st.prior.label_map))
        except (TypeError, ValueError):
            panel = None
        box.show_entry(st.session.entry(st.selected), st.fill_context().to_mm, panel)

    def _what_f_does(self) -> str:
        """The stage line while idle: which gaps F fills, and with what."""
        st = self.state
        method = self.win.fill_panel.method.currentText()
        if st.session is None or st.selected is None:
            return f"select a gap: F fills it and the gaps that vanished with it ({method})"
        gaps = self.review.target_gaps()
        s, g = st.session, st.selected
        if len(gaps) <= 1:
            return f"F: {method} on {s.label(g)} {s.frames_text(g)}"
        first = s.first_frame + min(x.start for x in gaps)
        last = s.first_frame + max(x.stop for x in gaps) - 1
        alone = f"Shift+F: {s.label(g)} alone"
        return f"F: {method} on {len(gaps)} gaps with {s.label(g)}, frames {first}..{last} ({alone})"

    def switch_candidate(self) -> bool:
        """B: the selected gaps' other candidates become the ones under review (one undoable step)."""
        session, selected = self.state.session, self.state.selected
        if session is None or selected is None:
            return False
        gaps = session.with_previous(self.review.target_gaps())
        if not gaps:
            self.say("no other candidate to switch to: refill the gap (F) and the current one is kept as B", 6000)
            return False
        done = self.review.push(lambda: SwapCandidates(session, gaps))
        e = session.entry(selected)
        if done and e.candidate is not None:
            words = provenance.describe(e.candidate, self.state.fill_context().to_mm, request=e.request)
            self.say(f"now under review: {words} (decide again: A or R)", 8000)
        return done

    def load_candidate_settings(self, which: str = "A") -> bool:
        """Put the settings that made the selected gap's candidate A (or B) into the fill panel."""
        st = self.state
        e = st.session.entry(st.selected) if st.session is not None and st.selected else None
        c = (e.candidate if which == "A" else e.previous) if e is not None else None
        if c is None or e is None:
            return False
        request = e.request if which == "A" else e.previous_request
        s = provenance.settings_of(c, request)
        if s.method not in METHODS:
            self.say(f"{c.method}: not a method this version offers", 6000)
            return False
        p = self.win.fill_panel
        p.method.setCurrentText(s.method)
        if s.k is not None:
            p.k.setValue(s.k)
        for name in WEIGHTS:
            v = getattr(s, name)
            if v is not None:
                p.weight(name).set_value(v)
        if s.self_prior is not None:
            p.own_take.setChecked(s.self_prior)
        for i in range(p.donors.count()):
            item = p.donors.item(i)
            item.setSelected(item.data(QtCore.Qt.ItemDataRole.UserRole) in s.donors)
        note = ""
        if s.prior is not None and list(s.prior) != list(st.prior.paths or []):
            missing = [q for q in s.prior if not Path(q).exists()]
            if missing:
                note = f"; its prior {Path(missing[0]).name} is not there any more, the prior stays as it was"
            else:
                if tuple(s.label_map) != tuple(st.prior.label_map):
                    st.prior.label_map = tuple(s.label_map)
                self.priors.set_prior(list(s.prior) or None)
        self.say(f"loaded {which}'s settings: {provenance.describe(c, request=request)}{note}", 8000)
        self.update_candidate_box()
        return True

    def show_unfillable(self, why: str) -> None:
        """ "details" in the candidate box: the whole reason the gap could not be filled."""
        st = self.state
        if not why or st.session is None or st.selected is None:
            return
        where = f"{st.session.label(st.selected)} {st.session.frames_text(st.selected)}"
        dialogs.message(self.win, "info", "Why this gap is not filled", f"{where}:\n\n{why}")

    # -- bones ---------------------------------------------------------------------------
    def set_bone_tolerance(self, tolerance: float, save: bool = True) -> None:
        """A filled stick this far off its median length (a fraction) is red, in 3-D and on the strip."""
        t = tolerance if 0.0 < tolerance < 10.0 else keys.BONE_TOLERANCE.default
        self.win.view3d.set_bone_tolerance(t)
        self.win.curves.bones.set_tolerance(t)
        if save:
            self.win.settings.set(keys.BONE_TOLERANCE, t)

    def edit_bone_tolerance(self) -> bool:
        """View > Bone length tolerance: asked in percent, kept for the next start."""
        dlg = ToleranceDialog(self.win, self.win.view3d.bone_tolerance)
        if not dialogs.run_dialog(dlg):
            return False
        self.set_bone_tolerance(dlg.tolerance())
        self.say(f"bones: a filled stick more than {100 * dlg.tolerance():g} % off its length is red", 6000)
        return True

    # -- 3-D: trail, framing, click ------------------------------------------------------
    def frame_gap(self) -> bool:
        """G: the camera centred on the selected markers at the playhead, zoomed to them."""
        done = self.win.view3d_panel.frame_gap()
        if not done:
            self.say("frame the gap: select a gap first (its markers are framed at the playhead)", 5000)
        return done

    def _trail_gaps(self) -> list[Gap]:
        """The selected gap and those selected with it that overlap it in time."""
        g = self.state.selected
        if g is None:
            return []
        picked = list(self.state.selection or self.win.table.selected_gaps() or [g])
        return [g] + [h for h in picked if h != g and h.start < g.stop and g.start < h.stop]

    def update_trail(self) -> None:
        v, session, take = self.win.view3d, self.state.session, self.state.take
        gaps = self._trail_gaps()
        if session is None or take is None or not gaps or not self.win.view3d_panel.trail.isChecked():
            v.set_trail(None)
            return
        margin = max(int(round(TRAIL_MARGIN_S * take.rate)), 5)
        lo = min(g.start for g in gaps) - margin
        hi = max(g.stop for g in gaps) + margin
        markers = {g.marker for g in gaps}
        others: dict[int, list[tuple[int, np.ndarray]]] = {}
        for g in session.gaps:
            e = session.entries[g]
            if (
                g.marker in markers
                and g.start < hi
                and lo < g.stop
                and e.previous is not None
                and e.candidate is not None
            ):
                others.setdefault(g.marker, []).append((g.start, e.previous.values))
        v.set_trail((lo, hi), others)

    def marker_clicked(self, marker: int) -> None:
        """A click on a marker in 3-D: review its gap at the playhead, else show its curves."""
        session = self.state.session
        if session is None:
            return
        frame = self.win.playback.frame
        here = [g for g in session.gaps if g.marker == marker and g.start <= frame < g.stop]
        if here:
            self.review.select_gap(here[0])
            return
        mine = [g for g in session.gaps if g.marker == marker]
        label = session.labels[marker]
        self.win.view3d.set_selected_marker(marker)
        curves = self.win.curves
        curves.gap = None
        curves.marker = marker
        curves.refresh()
        if mine:
            near = min(mine, key=lambda g: min(abs(g.start - frame), abs(g.stop - 1 - frame)))
            text = f"{label}: no gap at this frame; its nearest is {session.frames_text(near)} (N/P or click it)"
        else:
            text = f"{label}: no gap in this take"
        self.say(text, 8000)


def fragment_text(session: ReviewSession, gap: Gap) -> str:
    """ "from unlabelled *3, frames 601..690": the gap's first candidate, where a fragment fits it."""
    f = session.findings.fragment_for(gap)
    if f is None:
        return ""
    first = session.first_frame
    return f"from unlabelled {session.labels[f.markers[0]]}, frames {first + f.start}..{first + f.stop - 1}"
