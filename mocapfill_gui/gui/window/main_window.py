"""The main window: builds the views and the parts that act for it, over one shared state.

The window owns the widgets (timeline, curves, 3-D view, gap table, fill panel), the
QUndoStack hosting the session's commands, the playback clock, the background jobs it starts
(``workers``) and ``state``, the one typed object (``WindowState``) that says which take and
review are open, what is selected and which prior serves. What the window does is done by
its parts, each a typed attribute: ``take_view`` (showing the take), ``review`` (selection
and decisions), ``tools`` (the review aids), ``fill_flow``, ``findings`` (the check's findings
and hand cuts), ``priors``, ``files``, ``exports`` and ``window_layout``. They see the window
as ``Shell`` and are handed the parts
they call, so none of them imports this module. This mirrors napari's ``_QtMainWindow`` with
its ``Window`` over a Qt-free model.
"""

from __future__ import annotations

import logging
from pathlib import Path

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.curves.panel import CurvesPanel
from mocapfill_gui.gui.fill_jobs import FillController
from mocapfill_gui.gui.panels.candidate_box import CandidateBox
from mocapfill_gui.gui.panels.elided import ElidedLabel
from mocapfill_gui.gui.panels.fill_panel import FillPanel
from mocapfill_gui.gui.panels.message_log import MessageLog
from mocapfill_gui.gui.panels.overlays import BusyOverlay, FirstUseHint
from mocapfill_gui.gui.settings import AppSettings, layout_setting, make_settings
from mocapfill_gui.gui.style import LOCK_BADGE
from mocapfill_gui.gui.table import bulk_accept, quality_light
from mocapfill_gui.gui.table.findings_table import FindingsPanel
from mocapfill_gui.gui.table.gap_table import GapTablePanel
from mocapfill_gui.gui.timeline.events import EventMarks
from mocapfill_gui.gui.timeline.findings_marks import FindingMarks
from mocapfill_gui.gui.timeline.gap_timeline import GapTimeline
from mocapfill_gui.gui.timeline.playback import Playback
from mocapfill_gui.gui.view3d.panel import View3DPanel
from mocapfill_gui.gui.view3d.view import View3D
from mocapfill_gui.gui.window.exports import Exports
from mocapfill_gui.gui.window.fill_flow import FillFlow
from mocapfill_gui.gui.window.findings_flow import FindingsFlow
from mocapfill_gui.gui.window.layout import WindowLayout
from mocapfill_gui.gui.window.menus import build_menus
from mocapfill_gui.gui.window.prior_choice import PriorChoice
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.review_tools import ReviewTools
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.state import WindowState
from mocapfill_gui.gui.window.take_files import TakeFiles
from mocapfill_gui.gui.window.take_view import APP_NAME, TakeView
from mocapfill_gui.gui.workers import WorkerGroup

log = logging.getLogger(__name__)
# closing waits this long for the window's jobs (a cancelled fill reaching its next check); the
# window is hidden by then, and a job still running keeps the review's lock until it ends
CLOSE_WAIT_MS = 30000
# the status bar's permanent fields give up at most these shares of its width, so the message
# at the left keeps room (the whole of every field and message is in the tooltips and the log)
STATUS_SHARES = (0.3, 0.26, 0.17)


class MainWindow(Shell):
    def __init__(self, settings: AppSettings | None = None):
        super().__init__()
        self.settings = settings or make_settings()
        self.state = WindowState()
        self.undo_stack = QtGui.QUndoStack(self)
        self.playback = Playback(self)
        self.workers = WorkerGroup()
        self.fills = FillController(self.workers, self)
        # the parts, each given the ones it calls: they keep references only, and act once the
        # widgets exist
        self.window_layout = WindowLayout(self)
        self.priors = PriorChoice(self)
        self.review = Review(self)
        self.tools = ReviewTools(self, self.window_layout, self.review, self.priors)
        self.take_view = TakeView(self, self.window_layout, self.review, self.tools)
        self.fill_flow = FillFlow(self, self.review, self.priors)
        self.findings = FindingsFlow(self, self.review, self.take_view, self.tools)
        self.exports = Exports(self)
        self.files = TakeFiles(self, self.priors, self.take_view)
        self.setWindowTitle(APP_NAME)
        self.setAcceptDrops(True)
        options = QtWidgets.QMainWindow.DockOption
        self.setDockOptions(options.AnimatedDocks | options.AllowTabbedDocks)
        self._build_widgets()
        self.menu_actions = build_menus(self, parts=self)  # the toggles, undo/redo and recent files other parts read
        self._connect()
        self.restore_settings()

    # -- construction ------------------------------------------------------------------
    def _build_widgets(self) -> None:
        self.timeline = GapTimeline()
        self.curves = CurvesPanel()
        self.view3d = View3D()
        self.view3d_panel = View3DPanel(self.view3d)
        self.table = GapTablePanel()
        self.quality_light = quality_light.install(self.table.view, self.settings)
        bulk_accept.remember_threshold(self.table.threshold, self.settings)
        self.fill_panel = FillPanel()
        self.candidate_box = CandidateBox()
        self.event_marks = EventMarks(self.timeline)
        self.split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
        self.busy = BusyOverlay(self, self.split)  # "opening …" while a take or a prior loads
        self.hint = FirstUseHint(self, self.split)  # low over the curves: the timeline is short now
        self.bottom = QtWidgets.QSplitter(QtCore.Qt.Orientation.Horizontal)
        self.bottom.addWidget(self.view3d_panel)
        self.bottom.addWidget(self.curves)
        self.bottom.setSizes([500, 500])
        self.split.addWidget(self.timeline)
        self.split.addWidget(self.bottom)
        self.split.setSizes([250, 670])  # the review's stage below the timeline
        self.setCentralWidget(self.split)
        self.fill_area = self.window_layout.fill_dock_area()
        right = QtCore.Qt.DockWidgetArea.RightDockWidgetArea
        self.fill_dock = self._dock("Fill", self.fill_column, right)
        self.table_dock = self._dock("Gaps", self.table, right)
        self.findings_panel = FindingsPanel()
        self.finding_marks = FindingMarks(self.timeline)
        self.findings_dock = self._dock("Findings", self.findings_panel, right)
        self.tabifyDockWidget(self.table_dock, self.findings_dock)  # beside the gaps, a tab away
        self.table_dock.raise_()
        self.window_layout.arrange_table()
        self.status_lock = QtWidgets.QLabel("")  # shown when another instance writes this take's review
        self.status_lock.setStyleSheet(LOCK_BADGE)
        self.status_lock.hide()
        self.status_take = ElidedLabel("no take open - File > Open, drop a C3D file here, or run with --demo")
        self.status_counts = ElidedLabel("")
        self.status_frame = ElidedLabel("")
        sb = self.statusBar()
        self.messages = MessageLog(sb)
        # permanent, so the take's facts stay in view while a message shows at the left
        for label in (self.status_lock, self.status_take, self.status_counts, self.status_frame):
            sb.addPermanentWidget(label)

    def _dock(self, title: str, widget: QtWidgets.QWidget, area: QtCore.Qt.DockWidgetArea) -> QtWidgets.QDockWidget:
        dock = QtWidgets.QDockWidget(title, self)
        dock.setObjectName(f"dock_{title.lower()}")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    def _connect(self) -> None:
        pb, review, fill, priors = self.playback, self.review, self.fill_flow, self.priors
        pb.frame_changed.connect(self.take_view.frame_changed)
        self.timeline.seek_requested.connect(pb.seek)
        self.curves.seek_requested.connect(pb.seek)
        self.timeline.gap_clicked.connect(review.timeline_clicked)
        self.table.gap_selected.connect(lambda g, whole: review.select_gap(g, from_table=True, whole_group=whole))
        self.table.view.selectionModel().selectionChanged.connect(lambda *_: review.table_selection_changed())
        self.table.accept_requested.connect(review.accept)
        self.table.reject_requested.connect(review.reject)
        self.table.accept_better_requested.connect(review.accept_better)
        self.table.subject_changed.connect(self.timeline.set_subject_filter)
        self.fill_panel.fill_selected.connect(fill.fill_selected)
        self.fill_panel.fill_pending.connect(fill.fill_pending)
        self.fill_panel.cancel_requested.connect(fill.cancel_work)
        self.fill_panel.choose_prior.connect(priors.open_prior_dialog)
        self.fill_panel.build_here.connect(priors.build_prior_here)
        self.fill_panel.edit_label_map.connect(priors.edit_label_map)
        self.fill_panel.method_changed.connect(lambda _m: review.rank_donors())
        self.fills.progress.connect(self.fill_panel.show_progress)
        self.fills.busy_changed.connect(self.fill_panel.set_busy)
        self.fills.partial.connect(fill.partial)
        self.fills.finished.connect(fill.finished)
        self.fills.failed.connect(fill.failed)
        self.fills.cancelled.connect(fill.cancelled)
        self.tools.connect()
        self.findings.connect()

    # -- settings ----------------------------------------------------------------------
    def restore_settings(self) -> None:
        s, layout = self.settings, self.window_layout
        screen = layout.screen_key()  # the layout saved on a screen of this size, if any
        geometry = s.get(layout_setting(screen, "geometry"))
        if geometry is not None:
            self.restoreGeometry(geometry)
        else:
            layout.first_start_layout()
        docks = s.get(layout_setting(screen, "docks"))
        if docks is not None:
            layout.restored = self.restoreState(docks)
        split, bottom = s.get(layout_setting(screen, "split")), s.get(layout_setting(screen, "bottom"))
        if split is not None:
            self.split.restoreState(split)
            layout.split_touched = True  # the technician's own layout
        if bottom is not None:
            self.bottom.restoreState(bottom)
            layout.bottom_touched = True
        side = s.get(layout_setting(screen, "side"))
        if side is not None:
            self.view3d_panel.split.restoreState(side)
        self.split.splitterMoved.connect(layout.split_moved)
        self.bottom.splitterMoved.connect(layout.bottom_moved)
        self.fill_panel.restore_state(s)
        self.view3d_panel.restore_state(s)
        self.tools.set_bone_tolerance(s.get(keys.BONE_TOLERANCE), save=False)
        self.menu_actions.follow.setChecked(s.get(keys.FOLLOW))
        self.menu_actions.tests.setChecked(s.get(keys.LOCAL_TESTS))
        self.files.refresh_recent_menu()
        remembered = self.priors.remembered_prior()
        if remembered:  # checked against each take when it opens
            self.priors.set_prior(remembered, check=False, remember=False)

    def save_settings(self) -> None:
        s = self.settings
        screen = self.window_layout.screen_key()
        s.set(layout_setting(screen, "geometry"), self.saveGeometry())
        s.set(layout_setting(screen, "docks"), self.saveState())
        s.set(layout_setting(screen, "split"), self.split.saveState())
        s.set(layout_setting(screen, "bottom"), self.bottom.saveState())
        s.set(layout_setting(screen, "side"), self.view3d_panel.split.saveState())
        s.set(keys.FOLLOW, self.menu_actions.follow.isChecked())
        s.set(keys.LOCAL_TESTS, self.menu_actions.tests.isChecked())
        self.fill_panel.save_state(s)
        self.view3d_panel.save_state(s)
        s.sync()

    # -- closing ---------------------------------------------------------------------
    def closeEvent(self, ev: QtGui.QCloseEvent) -> None:
        self.fills.cancel_all()
        self.workers.cancel_all()  # background reads, checks and builds too
        self.playback.stop()
        self.save_settings()
        # decisions are on disk already; let every job of this window reach its next cancel
        # check, so no worker runs Python while the interpreter shuts down. The window goes
        # away first: on a busy machine that check can take seconds.
        self.hide()
        if not self.workers.wait(CLOSE_WAIT_MS):
            log.warning("closing with %d background job(s) still running", self.workers.running)
        if self.state.store is not None:
            self.release_store(self.state.store)  # another instance may write the review now (or once they end)
        super().closeEvent(ev)

    # -- Qt events -----------------------------------------------------------------------
    def resizeEvent(self, ev: QtGui.QResizeEvent) -> None:
        super().resizeEvent(ev)
        for label, share in zip((self.status_take, self.status_counts, self.status_frame), STATUS_SHARES):
            label.setMaximumWidth(max(int(share * ev.size().width()), 60))
        self.window_layout.fit_later()

    def showEvent(self, ev: QtGui.QShowEvent) -> None:
        super().showEvent(ev)
        self.window_layout.fit_later()

    def dragEnterEvent(self, ev: QtGui.QDragEnterEvent) -> None:
        if any(u.toLocalFile().lower().endswith(".c3d") for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev: QtGui.QDropEvent) -> None:
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.toLocalFile().lower().endswith(".c3d")]
        if paths:
            ev.acceptProposedAction()
            self.files.open_take(Path(paths[0]), background=True)
            if len(paths) > 1:  # one take at a time: say which, rather than open the others unseen
                self.statusBar().showMessage(f"opening {Path(paths[0]).name}, the first of {len(paths)} dropped", 8000)
