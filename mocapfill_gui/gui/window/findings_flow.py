"""The check's findings in the window (a main-window mixin): found when a take opens, listed beside
the gaps, drawn on the timeline, shown in 3-D before and after their fix, decided and undone like
fills, and the hand cut of frames of markers picked on the timeline.

The window shows, fills and exports the take with the accepted fixes applied (``fixed_take``):
the session finds its gaps again after every decided fix, and the views follow. The check runs in
the pool (a long take takes seconds) unless the review already holds its findings.
"""

from __future__ import annotations

import logging

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import FillContext, FindingKind, check_take, edits_of
from mocapfill_gui.gui.table.findings_table import FindingsPanel
from mocapfill_gui.gui.timeline.findings_marks import FindingMarks
from mocapfill_gui.gui.workers import BackgroundCall
from mocapfill_gui.review.fix_commands import DecideFindings, HandCut, describe
from mocapfill_gui.review.states import ACCEPTED, REJECTED

log = logging.getLogger(__name__)


class FindingsFlow:
    def _build_findings(self) -> None:
        self.findings_panel = FindingsPanel()
        self.finding_marks = FindingMarks(self.timeline)
        self.finding_key: str | None = None  # the finding under review
        self.show_recorded = False  # its markers as the file recorded them, not fixed
        self._check_call: BackgroundCall | None = None
        self._fixed = None  # (edits, the take with them applied)

    def _connect_findings(self) -> None:
        p = self.findings_panel
        p.finding_selected.connect(self.select_finding)
        p.accept_requested.connect(lambda: self.decide_findings(ACCEPTED))
        p.reject_requested.connect(lambda: self.decide_findings(REJECTED))
        p.reopen_requested.connect(lambda: self.decide_findings(None))
        p.before_toggled.connect(self._before_toggled)
        self.finding_marks.finding_clicked.connect(p.select)
        self.finding_marks.stretch_picked.connect(self._stretch_picked)

    # -- the take as fixed ----------------------------------------------------------------
    def fixed_take(self):
        """The open take with the accepted fixes applied: what is shown, filled and exported."""
        if self.take is None or self.session is None:
            return self.take
        edits = tuple(self.session.edits())
        if self._fixed is None or self._fixed[0] != edits or self._fixed[1].path != self.take.path:
            self._fixed = (edits, self.session.fixed_take(self.take))
        return self._fixed[1]

    def shown_positions(self):
        """Positions the views draw: the fixed take, or with the finding under review shown as
        recorded (``show_recorded``: its fix taken out if accepted) or as fixed (put in if waiting)."""
        fixed = self.fixed_take()
        key = self.finding_key
        if key is None or self.session is None or key not in self.session.findings:
            return fixed.positions
        e = self.session.findings.entry(key)
        accepted = e.decision == ACCEPTED
        if accepted != self.show_recorded:  # as the accepted fixes have it already
            return fixed.positions
        others = [x for x in self.session.findings.accepted() if x.key != key]
        return self.take.edited(edits_of(others if accepted else [*others, e.finding])).positions

    # -- a take opens --------------------------------------------------------------------
    def _findings_for_take(self) -> None:
        s = self.session
        self.finding_key, self.show_recorded = None, False
        self.findings_panel.before.blockSignals(True)
        self.findings_panel.before.setChecked(False)
        self.findings_panel.before.blockSignals(False)
        self.findings_panel.set_session(s)
        self.finding_marks.set_session(s)
        s.finding_listeners.append(self._findings_changed)
        s.regap_listeners.append(self._regapped)
        if self._check_call is not None:
            self._check_call.cancel()
            self._check_call = None
        if not s.findings.checked:
            self._start_check()

    def _start_check(self) -> None:
        ctx = FillContext.from_take(self.take)
        session = self.session

        def work(progress, cancel):
            return check_take(ctx, progress=progress)

        call = BackgroundCall(work, self)
        call.finished.connect(lambda found: self._check_done(session, found))
        call.failed.connect(lambda message: self._check_failed(session, message))
        self._check_call = call
        self.findings_panel.set_checking("checking the take for label swaps, spikes and unlabelled fragments…")
        call.start()

    def _check_done(self, session, found) -> None:
        if session is not self.session:
            return  # another take opened meanwhile
        self._check_call = None
        if self.read_only:  # shown, never saved: the holder of the review keeps its own
            session.findings.restore([(f, None) for f in found], True)
            session.regap()
            self._findings_changed()
        else:
            session.set_findings(found)
        n = len(found)
        self.statusBar().showMessage(
            f"check: {n} finding{'s' if n != 1 else ''} (swaps, spikes, unlabelled fragments) - see Findings", 8000
        )
        self.check_done.emit(n)

    def _check_failed(self, session, message: str) -> None:
        if session is self.session:
            self._check_call = None
            log.error("check of %s failed: %s", session.take_path, message)
            self.findings_panel.set_checking(f"the check failed: {message}")

    # -- the session changed -------------------------------------------------------------
    def _findings_changed(self) -> None:
        self.findings_panel.refresh()
        self.finding_marks.redraw()
        self.finding_marks.show(self.finding_key)
        self._refresh_positions()
        n = len(self.session.findings) if self.session is not None else 0
        self.findings_dock.setWindowTitle(f"Findings ({n})" if n else "Findings")
        self._update_candidate_box()
        self._update_status()

    def _regapped(self) -> None:
        """The accepted fixes changed which gaps there are: the gap views start over."""
        keep = self.selected if self.selected in self.session.entries else None
        self._show_take_views()
        self.finding_marks.redraw()
        if keep is not None:
            self.select_gap(keep)

    def _refresh_positions(self) -> None:
        """The fixed take's samples (or the finding under review before/after) into the views."""
        if self.take is None or self.display is None:
            return
        self.display[:] = self.shown_positions()
        self._apply_fills(self.session.gaps)
        self.curves.refresh()
        self.view3d.redraw()

    # -- review --------------------------------------------------------------------------
    def select_finding(self, key: str) -> None:
        s = self.session
        if s is None or key not in s.findings:
            return
        self.finding_key = key
        f = s.findings.entry(key).finding
        self.finding_marks.show(key)
        self.timeline.show_gap(Gap(f.markers[0], f.start, f.stop))
        self.view3d.set_selected_marker(f.target, list(f.markers))
        if not f.start <= self.playback.frame < f.stop:
            self.playback.seek(f.start + f.frames // 2)
        self._refresh_positions()
        self.statusBar().showMessage(f"{describe(s, f)}: {f.basis}", 12000)

    def _before_toggled(self, on: bool) -> None:
        self.show_recorded = on
        self._refresh_positions()

    def decide_findings(self, decision) -> bool:
        """Accept, reject or reopen (None) the findings selected in their table (or the one under review)."""
        if self.session is None:
            return False
        keys = self.findings_panel.selected_keys() or ([self.finding_key] if self.finding_key else [])
        if not keys:
            self.statusBar().showMessage("select a finding first (Findings)", 4000)
            return False
        return self._push(lambda: DecideFindings(self.session, keys, decision))

    def accept_fragment(self, gap: Gap) -> bool:
        """Take the waiting fragment that lies in ``gap`` (its first candidate) for its marker."""
        f = self.session.findings.fragment_for(gap) if self.session is not None else None
        if f is None:
            return False
        return self._push(lambda: DecideFindings(self.session, [f.key], ACCEPTED))

    # -- hand cut ------------------------------------------------------------------------
    def _stretch_picked(self, markers, start: int, stop: int) -> None:
        names = " ".join(self.session.labels[m] for m in markers) if self.session else ""
        first = self.take.first_frame if self.take is not None else 0
        self.statusBar().showMessage(
            f"picked {names} {first + start}..{first + stop - 1}: Edit > Cut stretch (X) makes it a gap", 10000
        )

    # no parameters: a QAction's triggered(bool) would land in them
    def cut_stretch(self) -> bool:
        """X: the frames picked on the timeline (Ctrl+drag) become a gap of each picked marker."""
        picked = self.finding_marks.stretch
        if picked is None:
            self.statusBar().showMessage("pick frames first: Ctrl+drag across marker rows on the timeline", 6000)
            return False
        return self.cut(*picked)

    def cut(self, markers, start: int, stop: int) -> bool:
        """Frames ``start:stop`` of ``markers`` marked bad: a gap of each (one undoable step)."""
        done = self._push(lambda: HandCut(self.session, markers, start, stop))
        if done:
            self.finding_marks.clear_stretch()
        return done

    def fragment_text(self, gap: Gap) -> str:
        """ "from unlabelled *3, frames 601..690": the gap's first candidate, where a fragment fits it."""
        f = self.session.findings.fragment_for(gap) if self.session is not None else None
        if f is None or f.kind != FindingKind.FRAGMENT:
            return ""
        first = self.session.first_frame
        return f"from unlabelled {self.session.labels[f.markers[0]]}, frames {first + f.start}..{first + f.stop - 1}"
