"""Selecting gaps and deciding on them: what F, A and R act on, and each decision one undoable
command on the session (A/R with the gaps that vanished together, Shift for one gap alone)."""

from __future__ import annotations

from collections.abc import Callable

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import METHODS, FillError, donor_candidates, split_by_subject
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.undo import push
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.review import ranges
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, Command, Decide, State

LOOP_MARGIN_S = 0.5  # played before and after the gap when looping over it


class Review(Part):
    def __init__(self, win: Shell) -> None:
        super().__init__(win)
        self.selected: list[Callable[[], None]] = []  # called after a gap was selected (the review aids)

    # -- selection ---------------------------------------------------------------------
    def select_gap(self, gap: Gap | None, from_table: bool = False, whole_group: bool = True) -> None:
        """Review ``gap``; with ``whole_group`` the gaps that vanished with it are selected too
        (F, A and R then act on all of them; with Shift, on ``gap`` alone)."""
        win, st = self.win, self.state
        session = st.session
        if session is None or gap is None or gap not in session.entries:
            return
        st.selected = gap
        if from_table:  # keep a multi-row selection made in the table
            picked = win.table.selected_gaps()
            st.selection = picked if gap in picked else [gap]
        else:
            st.selection = list(session.group_of(gap)) if whole_group else [gap]
            win.table.select(gap, whole_group=whole_group and len(st.selection) > 1)
        self.show_selection()
        win.timeline.show_gap(gap)
        win.curves.show_gap(gap)
        self.show_trace()
        self.rank_donors()
        for listener in self.selected:
            listener()
        if win.menu_actions.loop.isChecked():
            self.set_loop()
        if not gap.start <= win.playback.frame < gap.stop:
            win.playback.seek(gap.start + gap.frames // 2)

    def timeline_clicked(self, gap: Gap) -> None:
        mods = QtWidgets.QApplication.keyboardModifiers()
        self.select_gap(gap, whole_group=not mods & QtCore.Qt.KeyboardModifier.ShiftModifier)

    def table_selection_changed(self) -> None:
        st = self.state
        if st.selected is None or st.session is None:
            return
        picked = self.win.table.selected_gaps()
        if st.selected in picked and picked != st.selection:
            st.selection = picked
            self.show_selection()

    def show_selection(self) -> None:
        gap = self.state.selected
        if gap is None:
            return
        self.win.timeline.select(gap, self.state.selection)
        together = [g.marker for g in self.state.selection if g.start < gap.stop and gap.start < g.stop]
        self.win.view3d.set_selected_marker(gap.marker, together)

    def show_trace(self) -> None:
        s, gap = self.state.session, self.state.selected
        e = s.entry(gap) if s is not None and gap is not None else None
        c = e.candidate if e is not None and e.state in (CANDIDATE, ACCEPTED) else None
        self.win.view3d.set_trace(c.neighbours if c is not None else None)

    def rank_donors(self) -> None:
        """Offer the selected gap's donors best first (pattern, rigid); the engine ranks them."""
        panel, gap = self.win.fill_panel, self.state.selected
        method = panel.method.currentText()
        if self.state.take is None or gap is None or not METHODS[method].takes_donors:
            return
        part = next(p for p in split_by_subject(self.state.fill_context()) if gap.marker in p.columns)
        try:  # within the selected marker's actor, named as the take names them (Ben:LWRB)
            ranked = donor_candidates(part.ctx, part.local(gap), method)
            names = {lab: part.ctx.name_of(i) for i, lab in enumerate(part.ctx.labels)}
            ranked = [(names.get(lab, lab), score) for lab, score in ranked]
        except FillError as e:  # a gap with no usable donor: offer every marker, say why
            panel.set_donor_candidates(None)
            panel.donor_note.setText(f"donors: automatic ({e})")
            return
        panel.set_donor_candidates(ranked)

    def target_gaps(self, whole_groups: bool = True) -> list[Gap]:
        """What F, A and R act on: the selection, each gap with its whole group; without
        ``whole_groups`` (Shift), the selected gap alone (or exactly the rows picked in the table)."""
        st, table = self.state, self.win.table
        if st.selected is None or st.session is None:
            return []
        rows = table.selected_gaps()
        several = st.selected in rows and table.selected_row_count() > 1
        if not whole_groups:
            return rows if several else [st.selected]
        base = rows if several else (st.selection if st.selected in st.selection else [st.selected])
        return st.session.with_groups(base)

    def step_gap(self, delta: int) -> None:
        gap = self.win.table.step_from(self.state.selected, delta)
        if gap is not None:
            self.select_gap(gap)

    def set_loop(self) -> None:
        g, take = self.state.selected, self.state.take
        if self.win.menu_actions.loop.isChecked() and g is not None and take is not None:
            margin = max(int(take.rate * LOOP_MARGIN_S), g.frames // 2)
            self.win.playback.set_loop(g.start - margin, g.stop + margin)
        else:
            self.win.playback.set_loop(None)

    # -- decisions ---------------------------------------------------------------------
    def push(self, make: Callable[[], Command]) -> bool:
        """Make a command and push it as one undoable step; False if refused or impossible."""
        session = self.state.session
        if session is None or self.refuse_if_read_only():
            return False
        try:
            cmd = make()
        except ValueError as e:
            self.say(str(e), 6000)
            return False
        push(self.win.undo_stack, session, cmd, show=self.show_undone)
        return True

    def show_undone(self, gaps: list[Gap]) -> None:
        """After Ctrl+Z / Ctrl+Shift+Z: select what changed, unless the selection is among it."""
        if gaps and self.state.selected not in gaps:
            self.select_gap(min(gaps, key=lambda g: (g.start, g.marker)))

    # no parameters: a QAction's triggered(bool) would land in them
    def accept(self) -> bool:
        """A: the selection, each gap with its whole group."""
        return self._decide(ACCEPTED, whole_groups=True)

    def reject(self) -> bool:
        return self._decide(REJECTED, whole_groups=True)

    def accept_one(self) -> bool:
        """Shift+A: the selected gap alone."""
        return self._decide(ACCEPTED, whole_groups=False)

    def reject_one(self) -> bool:
        return self._decide(REJECTED, whole_groups=False)

    def _decide(self, decision: State, whole_groups: bool) -> bool:
        session = self.state.session
        if session is None:
            return False
        return self.push(lambda: Decide(session, self.target_gaps(whole_groups), decision))

    def accept_better(self, max_error_mm: float, split: bool = False) -> bool:
        """``max_error_mm`` as the threshold box shows it; ranges are in the take's units. A group
        is taken or left whole by the upper end of its range; ``split`` (Shift+click on the
        button) judges each marker by its own.

        Ends with a summary: how many were taken and which were left, and why."""
        session = self.state.session
        if self.state.take is None or session is None:
            return False
        to_mm = self.state.fill_context().to_mm
        limit = max_error_mm / to_mm
        text = f"{max_error_mm:g} mm"
        plan = ranges.plan_accept_better(session, limit, split)
        done = bool(plan.gaps) and self.push(lambda: ranges.accept_better_than(session, limit, text, split))
        if plan.gaps and not done:
            return False  # refused (read-only): said already
        summary = ranges.accept_better_summary(session, plan, text, to_mm, done, split)
        self.say(summary.split("\n\n")[0], 10000)
        dialogs.message(self.win, "info", "Accept all better than", summary)
        return done
