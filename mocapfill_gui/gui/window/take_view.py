"""Showing the open take: its session in every view, the views kept up to date as the session
changes, the status bar's facts and the title, and the read-only badge.

Widgets never change the session themselves; they ask the window's parts, which push a
command, and every widget updates from the session's change notification (``gaps_changed``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.skeleton import median_lengths, sticks_by_subject
from mocapfill_gui.core.take import Take
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.window.layout import WindowLayout
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.review_tools import ReviewTools
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.state import TakeDisplay
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED, ReviewSession
from mocapfill_gui.review.store import ReviewStore

log = logging.getLogger(__name__)
APP_NAME = "mocapfill"


class TakeView(Part):
    def __init__(self, win: Shell, layout: WindowLayout, review: Review, tools: ReviewTools) -> None:
        super().__init__(win)
        self.layout, self.review, self.tools = layout, review, tools

    def set_take(self, take: Take, session: ReviewSession, store: ReviewStore | None, restored: int = 0) -> None:
        """Show a loaded take and its (possibly restored) session."""
        win, st = self.win, self.state
        win.fills.cancel_all()
        old_store = st.store
        st.open(take, session, store)
        if old_store is not None and old_store is not store:
            win.release_store(old_store)  # this window no longer writes that review
        win.undo_stack.clear()
        save = session.autosave
        session.autosave = (lambda s: self._autosave(save, s)) if save else None
        session.listeners.append(self.gaps_changed)
        self.show_views()
        win.playback.reset(take.n_frames, take.rate)
        self.update_title()
        self.update_status()
        self.show_read_only()
        self.tools.for_take(take)
        if session.gaps:  # start with the worst gap
            self.review.select_gap(max(session.gaps, key=lambda g: (g.frames, -g.start)))
        where = f"autosave in {store.folder}" if store is not None else "no autosave"
        if store is not None and st.read_only:
            where = f"read-only: {store.holder.describe()} writes the review in {store.folder}"
        if restored:
            self.say(f"restored {restored} decisions and candidates; {where}", 10000)
        else:
            self.say(where, 8000)
        win.take_opened.emit(str(take.path))

    def show_views(self) -> None:
        """The take (with its accepted fixes) and the session's gaps into every view; again after
        a decided fix changed which gaps there are (the selection then starts over)."""
        win, st = self.win, self.state
        take, session = st.take, st.session
        assert take is not None and session is not None
        shown = st.fixed_take()
        st.selected, st.selection = None, []
        display = st.display = TakeDisplay.of(shown)
        display.positions[:] = st.shown_positions()
        display.apply(session, session.gaps)
        labels, subjects = take.display_labels, take.subject_of
        win.timeline.set_session(
            session,
            labels,
            take.n_frames,
            take.rate,
            no_data=display.no_data,
            subjects=subjects,
            first_frame=take.first_frame,
        )
        to_mm = st.fill_context().to_mm
        win.curves.set_take(display.positions, session, take.units, to_mm)
        sticks = sticks_by_subject(take.canonical, subjects, shown.positions)
        medians = median_lengths(shown.positions, np.asarray(sticks, dtype=np.int64).reshape(-1, 2))  # the recording's
        win.view3d.set_take(
            display.positions,
            display.filled,
            sticks,
            take.units,
            subjects=subjects,
            fill_kind=display.fill_kind,
            labels=labels,
            bone_medians=medians,
            first_frame=take.first_frame,
        )
        win.curves.bones.set_take(display.positions, display.fill_kind, sticks, medians, take.first_frame)
        win.table.set_session(session, to_mm)
        self.layout.fit_table()
        win.fill_panel.set_labels(labels)
        self.update_status()

    def _autosave(self, save: Callable[[ReviewSession], None], session: ReviewSession) -> None:
        try:
            save(session)
        except OSError as e:
            log.error("autosave of %s failed: %s", session.take_path, e)
            self.say(f"autosave failed: {e}", 10000)
            dialogs.message(
                self.win,
                "warning",
                "Autosave failed",
                f"The review could not be saved:\n{e}\n\nYour decisions are kept in memory; export before closing.",
            )

    def update_title(self) -> None:
        take = self.state.take
        if take is None:
            self.win.setWindowTitle(APP_NAME)
            return
        extra = " - synthetic demo" if self.state.demo else ""
        extra += " [read-only]" if self.state.read_only else ""
        self.win.setWindowTitle(f"{take.name}{extra} - {APP_NAME}")

    # -- read-only review (another instance writes it) -----------------------------------
    def show_read_only(self) -> None:
        store, badge = self.state.store, self.win.status_lock
        if store is not None and self.state.read_only:
            badge.setText(f"READ-ONLY ({store.holder.short()})")
            badge.setToolTip(f"{store.holder.describe()} is reviewing this take in {store.folder}")
        badge.setVisible(self.state.read_only)

    # -- the session changed -------------------------------------------------------------
    def gaps_changed(self, gaps: list[Gap]) -> None:
        win, st = self.win, self.state
        if st.session is None or st.display is None:
            return
        st.display.apply(st.session, gaps)
        win.timeline.update_gaps(gaps)
        win.table.gaps_changed(gaps)
        if win.curves.marker is not None and any(g.marker == win.curves.marker for g in gaps):
            win.curves.refresh()
        if st.selected in gaps:
            self.review.show_trace()
        self.tools.session_changed(gaps)
        win.view3d.redraw()
        self.update_status()

    def update_status(self) -> None:
        t, s, d = self.state.take, self.state.session, self.state.display
        if t is None or s is None or d is None:
            return
        no_data = f" ({len(d.no_data)} without data)" if d.no_data else ""
        self.win.status_take.setText(
            f"{t.name} | {t.n_frames} frames | {t.rate:g} Hz | {t.n_markers} markers{no_data} "
            f"| {d.missing_percent:.1f}% missing"
        )
        c = s.counts()
        found = f" | {len(s.findings)} findings" if len(s.findings) else ""
        self.win.status_counts.setText(
            f"| {len(s.gaps)} gaps: {c[UNFILLED]} unfilled, {c[CANDIDATE]} candidate, "
            f"{c[ACCEPTED]} accepted, {c[REJECTED]} rejected{found}"
        )
        self.frame_changed(self.win.playback.frame)

    def frame_changed(self, frame: int) -> None:
        win = self.win
        win.timeline.set_frame(frame)
        win.curves.set_frame(frame)
        win.view3d.set_frame(frame)
        t = self.state.take
        if t is not None:
            win.status_frame.setText(
                f"| frame {t.frame_number(frame)} of {t.frame_number(0)}..{t.frame_number(t.n_frames - 1)} "
                f"| {frame / t.rate:.2f} s"
            )
