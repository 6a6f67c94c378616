"""The check's findings in the window: found when a take opens, listed beside the gaps, drawn on the
timeline, shown in 3-D before and after their fix, decided and undone like fills, and the hand cut
of frames of markers picked on the timeline.

The window shows, fills and exports the take with the accepted fixes applied
(``WindowState.fixed_take``): the session finds its gaps again after every decided fix, and the
views start over (``TakeView.show_views``). The check runs in the pool (a long take takes seconds)
unless the review already holds its findings.
"""

from __future__ import annotations

import logging

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import FillContext, Finding, check_take
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.review_tools import ReviewTools
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.take_view import TakeView
from mocapfill_gui.gui.workers import BackgroundCall, CallSlot
from mocapfill_gui.review.fix_commands import DecideFindings, HandCut, describe
from mocapfill_gui.review.session import ReviewSession
from mocapfill_gui.review.states import ACCEPTED, REJECTED, State

log = logging.getLogger(__name__)


class FindingsFlow(Part):
    def __init__(self, win: Shell, review: Review, take_view: TakeView, tools: ReviewTools) -> None:
        super().__init__(win)
        self.review, self.take_view, self.tools = review, take_view, tools
        self.check = CallSlot()  # the check of the open take, while it runs

    def connect(self) -> None:
        win, p = self.win, self.win.findings_panel
        win.take_opened.connect(lambda _path: self.for_take())
        p.finding_selected.connect(self.select_finding)
        p.accept_requested.connect(lambda: self.decide(ACCEPTED))
        p.reject_requested.connect(lambda: self.decide(REJECTED))
        p.reopen_requested.connect(lambda: self.decide(None))
        p.before_toggled.connect(self._before_toggled)
        win.finding_marks.finding_clicked.connect(p.select)
        win.finding_marks.stretch_picked.connect(self._stretch_picked)
        win.candidate_box.fragment_requested.connect(self.accept_fragment)

    # -- a take opens --------------------------------------------------------------------
    def for_take(self) -> None:
        win, s = self.win, self.state.session
        if s is None:
            return
        p = win.findings_panel
        p.before.blockSignals(True)
        p.before.setChecked(False)
        p.before.blockSignals(False)
        p.set_session(s)
        win.finding_marks.set_session(s)
        s.finding_listeners.append(self.findings_changed)
        s.regap_listeners.append(self.regapped)
        self._title()
        if not s.findings.checked:
            self._start_check(s)

    def _start_check(self, session: ReviewSession) -> None:
        take = self.state.take
        assert take is not None
        ctx = FillContext.from_take(take)  # the take as recorded: findings are about its samples

        def work(progress, cancel) -> list[Finding]:
            return check_take(ctx, progress=progress)

        call = BackgroundCall(work, self.win.workers, self.win)
        call.finished.connect(lambda found: self._check_done(session, found))
        call.failed.connect(lambda message: self._check_failed(session, message))
        self.win.findings_panel.set_checking("checking the take for label swaps, spikes and unlabelled fragments…")
        self.check.start(call, cancel_old=True)

    def _check_done(self, session: ReviewSession, found: list[Finding]) -> None:
        if session is not self.state.session:
            return  # another take opened meanwhile
        if self.state.read_only:  # shown, never saved: the holder of the review keeps its own
            session.findings.restore([(f, None) for f in found], True)
            session.regap()
            self.findings_changed()
        else:
            session.set_findings(found)
        n = len(found)
        self.say(f"check: {n} finding{'s' if n != 1 else ''} (swaps, spikes, unlabelled fragments): see Findings", 8000)
        self.win.check_done.emit(n)

    def _check_failed(self, session: ReviewSession, message: str) -> None:
        if session is self.state.session:
            log.error("check of %s failed: %s", session.take_path, message)
            self.win.findings_panel.set_checking(f"the check failed: {message}")

    # -- the session changed -------------------------------------------------------------
    def findings_changed(self) -> None:
        win = self.win
        win.findings_panel.refresh()
        win.finding_marks.redraw()
        win.finding_marks.show(self.state.finding)
        self.refresh_positions()
        self._title()
        self.tools.update_candidate_box()
        self.take_view.update_status()

    def _title(self) -> None:
        s = self.state.session
        n = len(s.findings) if s is not None else 0
        self.win.findings_dock.setWindowTitle(f"Findings ({n})" if n else "Findings")

    def regapped(self) -> None:
        """The accepted fixes changed which gaps there are: the views start over on the fixed take."""
        s, keep = self.state.session, self.state.selected
        self.take_view.show_views()
        self.win.finding_marks.redraw()
        if s is not None and keep is not None and keep in s.entries:
            self.review.select_gap(keep)

    def refresh_positions(self) -> None:
        """The fixed take's samples (or the finding under review before or after) into the views."""
        st, win = self.state, self.win
        if st.take is None or st.session is None or st.display is None:
            return
        st.display.positions[:] = st.shown_positions()
        st.display.apply(st.session, st.session.gaps)
        win.curves.refresh()
        win.view3d.redraw()

    # -- review --------------------------------------------------------------------------
    def select_finding(self, key: str) -> None:
        st, win = self.state, self.win
        s = st.session
        if s is None or key not in s.findings:
            return
        st.finding = key
        f = s.findings.entry(key).finding
        win.finding_marks.show(key)
        win.timeline.show_gap(Gap(f.markers[0], f.start, f.stop))
        win.view3d.set_selected_marker(f.target, list(f.markers))
        if not f.start <= win.playback.frame < f.stop:
            win.playback.seek(f.start + f.frames // 2)
        self.refresh_positions()
        self.say(f"{describe(s, f)}: {f.basis}", 12000)

    def _before_toggled(self, on: bool) -> None:
        self.state.show_recorded = on
        self.refresh_positions()

    def decide(self, decision: State | None) -> bool:
        """Accept, reject or reopen (None) the findings picked in their table (or the one under review)."""
        s = self.state.session
        if s is None:
            return False
        keys = self.win.findings_panel.selected_keys() or ([self.state.finding] if self.state.finding else [])
        if not keys:
            self.say("select a finding first (Findings)", 4000)
            return False
        return self.review.push(lambda: DecideFindings(s, keys, decision))

    # no parameters: a QAction's triggered(bool) or a button's clicked(bool) would land in them
    def accept_fragment(self) -> bool:
        """Take the waiting fragment that lies in the selected gap (its first candidate) for its marker."""
        s, gap = self.state.session, self.state.selected
        f = s.findings.fragment_for(gap) if s is not None and gap is not None else None
        if s is None or f is None:
            return False
        return self.review.push(lambda: DecideFindings(s, [f.key], ACCEPTED))

    # -- hand cut ------------------------------------------------------------------------
    def _stretch_picked(self, markers: list[int], start: int, stop: int) -> None:
        s = self.state.session
        if s is not None:
            names = " ".join(s.labels[m] for m in markers)
            where = f"{s.first_frame + start}..{s.first_frame + stop - 1}"
            self.say(f"picked {names} {where}: Edit > Cut stretch (X) makes it a gap", 10000)

    def cut_stretch(self) -> bool:
        """X: the frames picked on the timeline (Ctrl+drag) become a gap of each picked marker."""
        picked = self.win.finding_marks.stretch
        if picked is None:
            self.say("pick frames first: Ctrl+drag across marker rows on the timeline", 6000)
            return False
        return self.cut(*picked)

    def cut(self, markers: list[int], start: int, stop: int) -> bool:
        """Frames ``start:stop`` of ``markers`` marked bad: a gap of each (one undoable step)."""
        s = self.state.session
        if s is None:
            return False
        done = self.review.push(lambda: HandCut(s, markers, start, stop))
        if done:
            self.win.finding_marks.clear_stretch()
        return done
