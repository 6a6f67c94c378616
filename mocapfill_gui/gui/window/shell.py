"""What the window's parts see of the main window: its signals, widgets, services and state.

``MainWindow`` builds all of it; a part is given the window typed as this class, and the few
other parts it calls, so the parts depend on one another in one direction only (layout and
prior, then review, review aids, the take's view, fills, exports, opening takes) and no
module of the window imports the module that builds it.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui.curves.panel import CurvesPanel
from mocapfill_gui.gui.fill_jobs import FillController
from mocapfill_gui.gui.panels.candidate_box import CandidateBox
from mocapfill_gui.gui.panels.fill_panel import FillPanel
from mocapfill_gui.gui.panels.message_log import MessageLog
from mocapfill_gui.gui.panels.overlays import BusyOverlay, FirstUseHint
from mocapfill_gui.gui.settings import AppSettings
from mocapfill_gui.gui.table.findings_table import FindingsPanel
from mocapfill_gui.gui.table.gap_table import GapTablePanel
from mocapfill_gui.gui.table.quality_light import QualityLight
from mocapfill_gui.gui.timeline.events import EventMarks
from mocapfill_gui.gui.timeline.findings_marks import FindingMarks
from mocapfill_gui.gui.timeline.gap_timeline import GapTimeline
from mocapfill_gui.gui.timeline.playback import Playback
from mocapfill_gui.gui.view3d.panel import View3DPanel
from mocapfill_gui.gui.view3d.view import View3D
from mocapfill_gui.gui.window.actions import Actions
from mocapfill_gui.gui.window.state import WindowState
from mocapfill_gui.gui.workers import WorkerGroup
from mocapfill_gui.review.store import ReviewStore


class Shell(QtWidgets.QMainWindow):
    take_opened = QtCore.Signal(str)
    fill_done = QtCore.Signal(object)  # list of outcomes, after they are in the session
    fill_cancelled = QtCore.Signal(object)  # the FillRequest, after what it had shown was taken back
    prior_checked = QtCore.Signal(bool)  # the background check of a newly chosen prior ended
    prior_changed = QtCore.Signal()  # the prior in use was set (chosen, restored with a take, dropped)
    check_done = QtCore.Signal(int)  # the check of a newly opened take ended: how many findings

    # services and state
    settings: AppSettings
    state: WindowState
    undo_stack: QtGui.QUndoStack
    playback: Playback
    workers: WorkerGroup  # every background job this window started
    fills: FillController
    menu_actions: Actions
    # views
    timeline: GapTimeline
    curves: CurvesPanel
    view3d: View3D
    view3d_panel: View3DPanel
    table: GapTablePanel
    quality_light: QualityLight
    fill_panel: FillPanel
    candidate_box: CandidateBox
    event_marks: EventMarks
    busy: BusyOverlay  # "opening …" while a take or a prior loads
    hint: FirstUseHint
    split: QtWidgets.QSplitter  # the timeline over the bottom row
    bottom: QtWidgets.QSplitter  # the 3-D view beside the curves
    fill_column: QtWidgets.QWidget  # the Fill dock's content: the fill's actions, the candidate box, the settings
    fill_area: QtWidgets.QScrollArea  # the fill panel's settings, scrolling in a short window
    fill_dock: QtWidgets.QDockWidget
    table_dock: QtWidgets.QDockWidget
    messages: MessageLog  # every status-bar message, whole (View > Message log)
    findings_panel: FindingsPanel  # the check's findings, a tab beside the gaps
    findings_dock: QtWidgets.QDockWidget
    finding_marks: FindingMarks  # the findings on the timeline, and the stretch picked for a hand cut
    status_lock: QtWidgets.QLabel  # shown when another instance writes this take's review
    status_take: QtWidgets.QLabel
    status_counts: QtWidgets.QLabel
    status_frame: QtWidgets.QLabel

    def release_store(self, store: ReviewStore) -> None:
        """Give up a review this window no longer shows, once no job of ours may still write it
        (a cancelled fill's worker writes its candidates into the store until it ends)."""
        self.workers.when_idle(store, store.close)
