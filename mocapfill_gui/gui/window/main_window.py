"""The main window: wires timeline, curves, 3-D view, gap table and fill panel to one session.

The window owns the take, the review session (Qt-free, autosaved), the QUndoStack hosting
the session's commands, the playback clock and the fill controller. Widgets never change the
session themselves; they ask the window, which pushes a command, and every widget updates
from the session's change notification.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.skeleton import sticks_by_subject
from mocapfill_gui.engine import METHODS, FillContext, FillError, donor_candidates, split_by_subject
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.curves.panel import CurvesPanel
from mocapfill_gui.gui.panels.fill_panel import FillPanel
from mocapfill_gui.gui.settings import make_settings
from mocapfill_gui.gui.style import LOCK_BADGE
from mocapfill_gui.gui.table import bulk_accept, quality_light
from mocapfill_gui.gui.table.gap_table import GapTablePanel
from mocapfill_gui.gui.timeline.gap_timeline import GapTimeline
from mocapfill_gui.gui.timeline.playback import Playback
from mocapfill_gui.gui.undo import push
from mocapfill_gui.gui.view3d.view import View3D
from mocapfill_gui.gui.window.file_actions import FileActions
from mocapfill_gui.gui.window.fill_flow import FillFlow
from mocapfill_gui.gui.window.layout import WindowLayout
from mocapfill_gui.gui.window.menus import build_menus
from mocapfill_gui.gui.window.review_tools import ReviewTools
from mocapfill_gui.gui.workers import FillController
from mocapfill_gui.review import ranges
from mocapfill_gui.review.session import (
    ACCEPTED,
    CANDIDATE,
    REJECTED,
    UNFILLED,
    Decide,
    ReviewSession,
)

log = logging.getLogger(__name__)
APP_NAME = "mocapfill"
CLOSE_WAIT_MS = 30000  # the window is gone by then; only a cancelled fill still reaching its next check


class MainWindow(FileActions, FillFlow, ReviewTools, WindowLayout, QtWidgets.QMainWindow):
    take_opened = QtCore.Signal(str)
    fill_done = QtCore.Signal(object)  # list of outcomes, after they are in the session
    fill_cancelled = QtCore.Signal(object)  # the FillRequest, after what it had shown was taken back
    prior_checked = QtCore.Signal(bool)  # the background check of a newly chosen prior ended

    def __init__(self, settings: QtCore.QSettings | None = None):
        super().__init__()
        self.settings = settings or make_settings()
        self.take = None
        self._ctx: FillContext | None = None
        self.session: ReviewSession | None = None
        self.store = None
        self.selected: Gap | None = None  # the gap under review
        self.selection: list[Gap] = []  # what F, A and R act on: its group, or the rows picked in the table
        self.last_cancel_s: float | None = None  # Cancel pressed to the fill stopped, for the benchmark
        self.prior = None  # None, or a list of database/C3D paths
        self.prior_pinned = False  # given on the command line: kept for every take
        self.label_map: tuple[tuple[str, str], ...] = ()  # take label -> database label
        self._prior_labels: list[str] = []  # the current prior database's labels, once checked
        self._last_prior_tried: list[str] | None = None
        self.demo = False
        self.display: np.ndarray | None = None  # take positions with candidate/accepted fills put in
        self.filled: np.ndarray | None = None
        self.fill_kind: np.ndarray | None = None  # (F, M) int8: 0 data or missing, 1 candidate, 2 accepted
        self.no_data: list[int] = []  # markers with no sample in the whole take
        self.undo_stack = QtGui.QUndoStack(self)
        self.playback = Playback(self)
        self.fills = FillController(self)
        self.setWindowTitle(APP_NAME)
        self.setAcceptDrops(True)
        self.setDockOptions(QtWidgets.QMainWindow.AnimatedDocks | QtWidgets.QMainWindow.AllowTabbedDocks)
        self._build_widgets()
        build_menus(self)
        self._connect()
        self.restore_settings()

    # -- construction ------------------------------------------------------------------
    def _build_widgets(self) -> None:
        self.timeline = GapTimeline()
        self.curves = CurvesPanel()
        self.view3d = View3D()
        self.table = GapTablePanel()
        self.quality_light = quality_light.install(self.table.view, self.settings)
        bulk_accept.remember_threshold(self.table.threshold, self.settings)
        self.fill_panel = FillPanel()
        self.split = QtWidgets.QSplitter(QtCore.Qt.Vertical)
        self._build_review_tools()
        self.bottom = QtWidgets.QSplitter(QtCore.Qt.Horizontal)
        self.bottom.addWidget(self.view3d_panel)
        self.bottom.addWidget(self.curves)
        self.bottom.setSizes([500, 500])
        self.split.addWidget(self.timeline)
        self.split.addWidget(self.bottom)
        self.split.setSizes([540, 380])
        self.setCentralWidget(self.split)
        self.fill_dock = self._dock("Fill", self.fill_dock_widget(), QtCore.Qt.RightDockWidgetArea)
        self.table_dock = self._dock("Gaps", self.table, QtCore.Qt.RightDockWidgetArea)
        self.arrange_table()
        self.status_lock = QtWidgets.QLabel("")  # shown when another instance writes this take's review
        self.status_lock.setStyleSheet(LOCK_BADGE)
        self.status_lock.hide()
        self.status_take = QtWidgets.QLabel("no take open - File > Open, drop a C3D file here, or run with --demo")
        self.status_counts = QtWidgets.QLabel("")
        self.status_frame = QtWidgets.QLabel("")
        sb = self.statusBar()
        # permanent, so the take's facts stay in view while a message shows at the left
        sb.addPermanentWidget(self.status_lock)
        sb.addPermanentWidget(self.status_take)
        sb.addPermanentWidget(self.status_counts)
        sb.addPermanentWidget(self.status_frame)

    def _dock(self, title: str, widget: QtWidgets.QWidget, area) -> QtWidgets.QDockWidget:
        dock = QtWidgets.QDockWidget(title, self)
        dock.setObjectName(f"dock_{title.lower()}")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    def _connect(self) -> None:
        pb = self.playback
        pb.frame_changed.connect(self._frame_changed)
        self.timeline.seek_requested.connect(pb.seek)
        self.curves.seek_requested.connect(pb.seek)
        self.timeline.gap_clicked.connect(self._timeline_clicked)
        self.table.gap_selected.connect(lambda g, whole: self.select_gap(g, from_table=True, whole_group=whole))
        self.table.view.selectionModel().selectionChanged.connect(lambda *_: self._table_selection_changed())
        self.table.accept_requested.connect(self.accept)
        self.table.reject_requested.connect(self.reject)
        self.table.accept_better_requested.connect(self.accept_better)
        self.table.subject_changed.connect(self.timeline.set_subject_filter)
        self.fill_panel.fill_selected.connect(self.fill_selected)
        self.fill_panel.fill_pending.connect(self.fill_pending)
        self.fill_panel.cancel_requested.connect(self.cancel_work)
        self.fill_panel.choose_prior.connect(self.open_prior_dialog)
        self.fill_panel.build_here.connect(self.build_prior_here)
        self.fill_panel.edit_label_map.connect(self.edit_label_map)
        self.fill_panel.method_changed.connect(lambda _m: self._rank_donors())
        self.fills.progress.connect(self.fill_panel.show_progress)
        self.fills.busy_changed.connect(self.fill_panel.set_busy)
        self.fills.partial.connect(self._fill_partial)
        self.fills.finished.connect(self._fill_finished)
        self.fills.failed.connect(self._fill_failed)
        self.fills.cancelled.connect(self._fill_cancelled)
        self._connect_review_tools()

    # -- take and session --------------------------------------------------------------
    def set_take(self, take, session: ReviewSession, store, restored: int = 0) -> None:
        """Show a loaded take and its (possibly restored) session."""
        self.fills.cancel_all()
        old_store = self.store
        self.take, self.session, self.store = take, session, store
        if old_store is not None and old_store is not store:
            old_store.close()  # this window no longer writes that review
        self._ctx = None
        self.undo_stack.clear()
        self.selected = None
        self.selection = []
        from mocapfill_gui.core.gaps import missing_mask

        mask = missing_mask(take.positions)
        self._missing_percent = float(mask.mean() * 100) if take.positions.size else 0.0
        self.no_data = [int(m) for m in np.flatnonzero(mask.all(axis=0))] if take.n_frames else []
        self.display = take.positions.copy()
        self.filled = np.zeros(take.positions.shape[:2], dtype=bool)
        self.fill_kind = np.zeros(take.positions.shape[:2], dtype=np.int8)
        save = session.autosave
        session.autosave = (lambda s: self._autosave(save, s)) if save else None
        session.listeners.append(self._gaps_changed)
        self._apply_fills(session.gaps)
        labels, subjects = take.display_labels, take.subject_of
        self.timeline.set_session(
            session,
            labels,
            take.n_frames,
            take.rate,
            no_data=self.no_data,
            subjects=subjects,
            first_frame=take.first_frame,
        )
        self.curves.set_take(self.display, session, take.units, self.fill_context().to_mm)
        sticks = sticks_by_subject(take.canonical, subjects, take.positions)
        self.view3d.set_take(
            self.display, self.filled, sticks, take.units, subjects=subjects, fill_kind=self.fill_kind, labels=labels
        )
        self.table.set_session(session, self.fill_context().to_mm)
        self.fit_table()
        self.fill_panel.set_labels(labels)
        self.playback.reset(take.n_frames, take.rate)
        self._update_title()
        self._update_status()
        self._show_read_only()
        self._review_tools_for_take(take)
        if session.gaps:  # start with the worst gap
            self.select_gap(max(session.gaps, key=lambda g: (g.frames, -g.start)))
        where = f"autosave in {store.folder}" if store is not None else "no autosave"
        if self.read_only:
            where = f"read-only: {store.holder.describe()} writes the review in {store.folder}"
        if restored:
            self.statusBar().showMessage(f"restored {restored} decisions and candidates; {where}", 10000)
        else:
            self.statusBar().showMessage(where, 8000)
        self.take_opened.emit(str(take.path))

    def _autosave(self, save, session) -> None:
        try:
            save(session)
        except OSError as e:
            log.error("autosave of %s failed: %s", session.take_path, e)
            self.statusBar().showMessage(f"autosave failed: {e}", 10000)
            dialogs.message(
                self,
                "warning",
                "Autosave failed",
                f"The review could not be saved:\n{e}\n\nYour decisions are kept in memory; export before closing.",
            )

    def _update_title(self) -> None:
        if self.take is None:
            self.setWindowTitle(APP_NAME)
            return
        extra = " - synthetic demo" if self.demo else ""
        extra += " [read-only]" if self.read_only else ""
        self.setWindowTitle(f"{self.take.name}{extra} - {APP_NAME}")

    # -- read-only review (another instance writes it) -----------------------------------
    @property
    def read_only(self) -> bool:
        return bool(self.store is not None and getattr(self.store, "read_only", False))

    def _show_read_only(self) -> None:
        if self.read_only:
            holder = self.store.holder
            self.status_lock.setText(f"READ-ONLY ({holder.short()})")
            self.status_lock.setToolTip(f"{holder.describe()} is reviewing this take in {self.store.folder}")
        self.status_lock.setVisible(self.read_only)

    def refuse_if_read_only(self) -> bool:
        """Decisions made here could not be saved: say so instead of making them."""
        if not self.read_only:
            return False
        dialogs.message(
            self,
            "warning",
            "Review is read-only",
            f"{self.take.path}\n\nis being reviewed by {self.store.holder.describe()}.\n\n"
            "This window shows the decisions saved there but cannot change them. "
            "Open the take again once that review is closed.",
        )
        return True

    def _apply_fills(self, gaps: list[Gap]) -> None:
        """Put candidate and accepted values into the display copy; rejected gaps stay missing."""
        for g in gaps:
            e = self.session.entry(g)
            sl = slice(g.start, g.stop)
            if e.candidate is not None and e.state in (CANDIDATE, ACCEPTED):
                self.display[sl, g.marker] = e.candidate.values
                self.filled[sl, g.marker] = True
            else:
                self.display[sl, g.marker] = np.nan
                self.filled[sl, g.marker] = False
        self._fill_kinds(gaps)

    def _gaps_changed(self, gaps: list[Gap]) -> None:
        self._apply_fills(gaps)
        self.timeline.update_gaps(gaps)
        self.table.gaps_changed(gaps)
        if self.curves.marker is not None and any(g.marker == self.curves.marker for g in gaps):
            self.curves.refresh()
        if self.selected in gaps:
            self._show_trace()
        self._review_tools_changed(gaps)
        self.view3d.redraw()
        self._update_status()

    def _update_status(self) -> None:
        t, s = self.take, self.session
        if t is None:
            return
        miss = self._missing_percent
        no_data = f" ({len(self.no_data)} without data)" if self.no_data else ""
        self.status_take.setText(
            f"{t.name} | {t.n_frames} frames | {t.rate:g} Hz | {t.n_markers} markers{no_data} | {miss:.1f}% missing"
        )
        c = s.counts()
        self.status_counts.setText(
            f"| {len(s.gaps)} gaps: {c[UNFILLED]} unfilled, {c[CANDIDATE]} candidate, "
            f"{c[ACCEPTED]} accepted, {c[REJECTED]} rejected"
        )
        self._frame_changed(self.playback.frame)

    def _frame_changed(self, frame: int) -> None:
        self.timeline.set_frame(frame)
        self.curves.set_frame(frame)
        self.view3d.set_frame(frame)
        if self.take is not None:
            t = self.take
            self.status_frame.setText(
                f"| frame {t.frame_number(frame)} of {t.frame_number(0)}..{t.frame_number(t.n_frames - 1)} "
                f"| {frame / t.rate:.2f} s"
            )

    # -- selection ---------------------------------------------------------------------
    def select_gap(self, gap: Gap | None, from_table: bool = False, whole_group: bool = True) -> None:
        """Review ``gap``; with ``whole_group`` the gaps that vanished with it are selected too
        (F, A and R then act on all of them; with Shift, on ``gap`` alone)."""
        if self.session is None or gap is None or gap not in self.session.entries:
            return
        self.selected = gap
        if from_table:  # keep a multi-row selection made in the table
            picked = self.table.selected_gaps()
            self.selection = picked if gap in picked else [gap]
        else:
            self.selection = list(self.session.group_of(gap)) if whole_group else [gap]
            self.table.select(gap, whole_group=whole_group and len(self.selection) > 1)
        self._show_selection()
        self.timeline.show_gap(gap)
        self.curves.show_gap(gap)
        self._show_trace()
        self._rank_donors()
        self._review_tools_for_selection()
        if self.loop_action.isChecked():
            self._set_loop()
        if not gap.start <= self.playback.frame < gap.stop:
            self.playback.seek(gap.start + gap.frames // 2)

    def _timeline_clicked(self, gap: Gap) -> None:
        mods = QtWidgets.QApplication.keyboardModifiers()
        self.select_gap(gap, whole_group=not mods & QtCore.Qt.ShiftModifier)

    def _table_selection_changed(self) -> None:
        if self.selected is None or self.session is None:
            return
        picked = self.table.selected_gaps()
        if self.selected in picked and picked != self.selection:
            self.selection = picked
            self._show_selection()

    def _show_selection(self) -> None:
        gap = self.selected
        if gap is None:
            return
        self.timeline.select(gap, self.selection)
        together = [g.marker for g in self.selection if g.start < gap.stop and gap.start < g.stop]
        self.view3d.set_selected_marker(gap.marker, together)

    def _show_trace(self) -> None:
        e = self.session.entry(self.selected) if self.selected else None
        c = e.candidate if e is not None and e.state in (CANDIDATE, ACCEPTED) else None
        self.view3d.set_trace(c.neighbours if c is not None else None)

    def _rank_donors(self) -> None:
        """Offer the selected gap's donors best first (pattern, rigid); the engine ranks them."""
        method = self.fill_panel.method.currentText()
        if self.take is None or self.selected is None or not METHODS[method].takes_donors:
            return
        part = next(p for p in split_by_subject(self.fill_context()) if self.selected.marker in p.columns)
        try:  # within the selected marker's actor, named as the take names them (Ben:LWRB)
            ranked = donor_candidates(part.ctx, part.local(self.selected), method)
            names = {lab: part.ctx.name_of(i) for i, lab in enumerate(part.ctx.labels)}
            ranked = [(names.get(lab, lab), score) for lab, score in ranked]
        except FillError as e:  # a gap with no usable donor: offer every marker, say why
            self.fill_panel.set_donor_candidates(None)
            self.fill_panel.donor_note.setText(f"donors: automatic ({e})")
            return
        self.fill_panel.set_donor_candidates(ranked)

    def target_gaps(self, whole_groups: bool = True) -> list[Gap]:
        """What F, A and R act on: the selection, each gap with its whole group; without
        ``whole_groups`` (Shift), the selected gap alone (or exactly the rows picked in the table)."""
        if self.selected is None or self.session is None:
            return []
        rows = self.table.selected_gaps()
        several = self.selected in rows and self.table.selected_row_count() > 1
        if not whole_groups:
            return rows if several else [self.selected]
        base = rows if several else (self.selection if self.selected in self.selection else [self.selected])
        return self.session.with_groups(base)

    def step_gap(self, delta: int) -> None:
        gap = self.table.step_from(self.selected, delta)
        if gap is not None:
            self.select_gap(gap)

    # -- decisions ---------------------------------------------------------------------
    def _push(self, make) -> bool:
        if self.session is None or self.refuse_if_read_only():
            return False
        try:
            cmd = make()
        except ValueError as e:
            self.statusBar().showMessage(str(e), 6000)
            return False
        push(self.undo_stack, self.session, cmd, show=self._show_undone)
        return True

    def _show_undone(self, gaps: list[Gap]) -> None:
        """After Ctrl+Z / Ctrl+Shift+Z: select what changed, unless the selection is among it."""
        if gaps and self.selected not in gaps:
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

    def _decide(self, decision, whole_groups: bool) -> bool:
        return self._push(lambda: Decide(self.session, self.target_gaps(whole_groups), decision))

    def accept_better(self, max_error_mm: float, split: bool = False) -> bool:
        """``max_error_mm`` as the threshold box shows it; ranges are in the take's units. A group
        is taken or left whole by the upper end of its range; ``split`` (Shift+click on the
        button) judges each marker by its own.

        Ends with a summary: how many were taken and which were left, and why."""
        if self.take is None or self.session is None:
            return False
        to_mm = self.fill_context().to_mm
        limit = max_error_mm / to_mm
        text = f"{max_error_mm:g} mm"
        plan = ranges.plan_accept_better(self.session, limit, split)
        good = plan.gaps
        done = bool(good) and self._push(lambda: ranges.accept_better_than(self.session, limit, text, split))
        if good and not done:
            return False  # refused (read-only): said already
        summary = ranges.accept_better_summary(self.session, plan, text, to_mm, done, split)
        self.statusBar().showMessage(summary.split("\n\n")[0], 10000)
        dialogs.message(self, "info", "Accept all better than", summary)
        return done

    # -- fills -------------------------------------------------------------------------
    def fill_selected(self):
        """F: the selected gaps, each with the gaps that vanished together with it."""
        return self.request_fill(self.target_gaps())

    def fill_one(self):
        """Shift+F: the selected gap alone."""
        return self.request_fill(self.target_gaps(whole_groups=False))

    def fill_pending(self):
        """Every gap without a decision: unfilled ones, and waiting candidates (refilled)."""
        return self.request_fill(self.session.pending() if self.session else [])

    # -- playback ----------------------------------------------------------------------
    def _set_loop(self) -> None:
        g = self.selected
        if self.loop_action.isChecked() and g is not None and self.take is not None:
            margin = max(int(self.take.rate * 0.5), g.frames // 2)
            self.playback.set_loop(g.start - margin, g.stop + margin)
        else:
            self.playback.set_loop(None)

    # -- settings, close, drag and drop ------------------------------------------------
    def restore_settings(self) -> None:
        s = self.settings
        geo = s.value("window/geometry")
        if geo is not None:
            self.restoreGeometry(geo)
        else:
            self.first_start_layout()
        state = s.value("window/state")
        if state is not None:
            self._layout_restored = self.restoreState(state)
        for name in ("split", "bottom"):
            v = s.value(f"window/{name}")
            if v is not None:
                getattr(self, name).restoreState(v)
                setattr(self, f"_{name}_touched", True)  # the technician's own layout
        self.split.splitterMoved.connect(self._split_moved)
        self.bottom.splitterMoved.connect(self._bottom_moved)
        self.fill_panel.restore_state(s)
        self.view3d_panel.restore_state(s)
        self.follow_action.setChecked(str(s.value("view/follow", "true")).lower() == "true")
        self.tests_action.setChecked(str(s.value("view/local_tests", "false")).lower() == "true")
        self.refresh_recent_menu()
        remembered = self.remembered_prior()
        if remembered:  # checked against each take when it opens
            self.set_prior(remembered, check=False, remember=False)

    def save_settings(self) -> None:
        s = self.settings
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/state", self.saveState())
        s.setValue("window/split", self.split.saveState())
        s.setValue("window/bottom", self.bottom.saveState())
        s.setValue("view/follow", self.follow_action.isChecked())
        s.setValue("view/local_tests", self.tests_action.isChecked())
        self.fill_panel.save_state(s)
        self.view3d_panel.save_state(s)
        s.sync()

    def closeEvent(self, ev: QtGui.QCloseEvent) -> None:
        self.fills.cancel_all()
        for name in ("_take_call", "_prior_check", "_prior_build"):  # background reads and builds
            call = getattr(self, name, None)
            if call is not None:
                call.cancel()
        self.playback.stop()
        self.save_settings()
        # decisions are on disk already; let a cancelled fill reach its next cancel check so
        # no worker thread is still running Python while the interpreter shuts down. The window
        # goes away first: on a busy machine that check can take seconds.
        self.hide()
        QtCore.QThreadPool.globalInstance().waitForDone(CLOSE_WAIT_MS)
        if self.store is not None:
            self.store.close()  # another instance may write the review now
        super().closeEvent(ev)

    def dragEnterEvent(self, ev) -> None:
        if any(u.toLocalFile().lower().endswith(".c3d") for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev) -> None:
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.toLocalFile().lower().endswith(".c3d")]
        if paths:
            ev.acceptProposedAction()
            self.open_take(Path(paths[0]), background=True)
            if len(paths) > 1:  # one take at a time: say which, rather than open the others unseen
                self.statusBar().showMessage(f"opening {Path(paths[0]).name}, the first of {len(paths)} dropped", 8000)
