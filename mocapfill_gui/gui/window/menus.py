"""Menus, toolbar and keyboard shortcuts of the main window; the actions other parts read come
back as ``Actions``."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Protocol

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.table import quality_light
from mocapfill_gui.gui.window.actions import Actions
from mocapfill_gui.gui.window.exports import Exports
from mocapfill_gui.gui.window.fill_flow import FillFlow
from mocapfill_gui.gui.window.findings_flow import FindingsFlow
from mocapfill_gui.gui.window.prior_choice import PriorChoice
from mocapfill_gui.gui.window.review import Review
from mocapfill_gui.gui.window.review_tools import ReviewTools
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.take_files import TakeFiles
from mocapfill_gui.review.states import State

SPEEDS = ["0.1x", "0.25x", "0.5x", "1x", "2x", "4x"]
NEIGHBOUR_MODES = (("overlay", "&Overlaid"), ("side", "&Side by side"), ("off", "&Hidden"))


class Parts(Protocol):
    """The parts the menus call (the main window holds them)."""

    files: TakeFiles
    exports: Exports
    priors: PriorChoice
    review: Review
    fill_flow: FillFlow
    tools: ReviewTools
    findings: FindingsFlow


def _action(
    win: Shell,
    menu: QtWidgets.QMenu | None,
    text: str,
    slot: Callable,
    shortcut: str | QtGui.QKeySequence.StandardKey | None = None,
    checkable: bool = False,
) -> QtGui.QAction:
    a = QtGui.QAction(text, win)
    if shortcut is not None:
        a.setShortcut(QtGui.QKeySequence(shortcut))
        a.setShortcutContext(QtCore.Qt.ShortcutContext.WindowShortcut)
    a.setCheckable(checkable)
    (a.toggled if checkable else a.triggered).connect(slot)
    if menu is not None:
        menu.addAction(a)
    win.addAction(a)  # shortcuts work while any child widget has focus
    return a


def build_menus(win: Shell, parts: Parts) -> Actions:
    files, exports, priors, review, fill = parts.files, parts.exports, parts.priors, parts.review, parts.fill_flow
    mb = win.menuBar()
    f = mb.addMenu("&File")
    _action(win, f, "&Open C3D…", files.open_take_dialog, QtGui.QKeySequence.StandardKey.Open)
    recent_menu = f.addMenu("Open &recent")
    _action(win, f, "Open &demo (synthetic)", files.open_demo)
    f.addSeparator()
    _action(win, f, "Open &prior database…", priors.open_prior_dialog)
    _action(win, f, "&Build prior database…", priors.build_prior_dialog)
    _action(win, f, "&Label map…", priors.edit_label_map)
    f.addSeparator()
    export = _action(win, f, "&Export cleaned C3D…", exports.export_dialog, "Ctrl+E")
    export_as = f.addMenu("Export &as")
    export_as.addAction(export)
    export_trc = _action(win, export_as, "&TRC for OpenSim…", partial(exports.export_text_dialog, "trc"))
    export_csv = _action(win, export_as, "&CSV…", partial(exports.export_text_dialog, "csv"))
    f.addSeparator()
    _action(win, f, "&Quit", win.close, QtGui.QKeySequence.StandardKey.Quit)

    e = mb.addMenu("&Edit")
    undo = win.undo_stack.createUndoAction(win, "&Undo")
    undo.setShortcut(QtGui.QKeySequence("Ctrl+Z"))
    redo = win.undo_stack.createRedoAction(win, "&Redo")
    redo.setShortcuts([QtGui.QKeySequence("Ctrl+Shift+Z"), QtGui.QKeySequence("Ctrl+Y")])
    for a in (undo, redo):
        e.addAction(a)
        win.addAction(a)
    e.addSeparator()
    _action(win, e, "&Accept fill (whole group)", review.accept, "A")
    _action(win, e, "&Reject fill (whole group)", review.reject, "R")
    _action(win, e, "&Fill selected (whole group)", fill.fill_selected, "F")
    e.addSeparator()
    _action(win, e, "Accept this gap only", review.accept_one, "Shift+A")
    _action(win, e, "Reject this gap only", review.reject_one, "Shift+R")
    _action(win, e, "Fill this gap only", fill.fill_one, "Shift+F")
    e.addSeparator()
    _action(win, e, "Fill all &pending (gaps without a candidate)", fill.fill_pending)
    _action(win, e, "Fill all a&gain (waiting candidates too)", fill.fill_all_again)
    _action(win, e, "Switch to the other candidate (A/B)", parts.tools.switch_candidate, "B")
    e.addSeparator()
    _action(win, e, "&Next gap", partial(review.step_gap, 1), "N")
    _action(win, e, "&Previous gap", partial(review.step_gap, -1), "P")
    e.addSeparator()
    findings = parts.findings
    _action(win, e, "&Cut stretch (the frames picked with Ctrl+drag)", findings.cut_stretch, "X")
    _action(win, e, "Accept the selected finding's fix", lambda *_: findings.decide(State.ACCEPTED))
    _action(win, e, "Reject the selected finding", lambda *_: findings.decide(State.REJECTED))

    v = mb.addMenu("&View")
    play = _action(win, v, "&Play / pause", win.playback.toggle, "Space")
    _action(win, v, "Step &back", partial(win.playback.step, -1), "Left")
    _action(win, v, "Step &forward", partial(win.playback.step, 1), "Right")
    loop = _action(win, v, "&Loop over selected gap", lambda on: review.set_loop(), "L", checkable=True)
    follow = _action(win, v, "F&ollow the actor", partial(_follow, win), checkable=True)
    tests = _action(win, v, "Local &tests on the curves", parts.tools.show_local_tests, "T", checkable=True)
    tests.setIconText("local tests")
    n = v.addMenu("&Neighbour poses")
    group = QtGui.QActionGroup(win)
    neighbours: dict[str, QtGui.QAction] = {}
    for i, (mode, text) in enumerate(NEIGHBOUR_MODES):
        a = _action(win, n, text, partial(_neighbours, win, mode), f"Ctrl+{i + 1}", checkable=True)
        a.setChecked(mode == "overlay")
        group.addAction(a)
        neighbours[mode] = a
    win.view3d_panel.mode_changed.connect(lambda mode: neighbours[mode].setChecked(True))
    _action(win, v, "&Frame the gap", parts.tools.frame_gap, "G")
    trails = _action(win, v, "Trails of every selected &marker", win.view3d_panel.trail.set_all, checkable=True)
    win.view3d_panel.trail.all_toggled.connect(trails.setChecked)
    _action(win, v, "&Bone length tolerance…", parts.tools.edit_bone_tolerance)
    thresholds = partial(quality_light.edit_thresholds, win, win.quality_light, win.settings)
    _action(win, v, "&Quality light thresholds…", lambda: thresholds())
    v.addSeparator()
    _action(win, v, "&Message log…", lambda: win.messages.show(win))
    v.addAction(win.table_dock.toggleViewAction())
    v.addAction(win.findings_dock.toggleViewAction())
    v.addAction(win.fill_dock.toggleViewAction())

    h = mb.addMenu("&Help")
    _action(
        win,
        h,
        "&Keyboard shortcuts",
        lambda: dialogs.message(win, "info", "Keyboard shortcuts", dialogs.shortcuts_text()),
        "F1",
    )
    _action(win, h, "Show the first-use &hint", lambda: win.hint.offer(win.settings, again=True))
    _action(win, h, "&About", lambda: dialogs.message(win, "info", "About mocapfill", _about()))

    speed_box = _toolbar(win, review, (loop, follow, tests))
    return Actions(
        recent_menu, export, export_trc, export_csv, undo, redo, play, loop, follow, tests, neighbours, speed_box
    )


def _neighbours(win: Shell, mode: str, on: bool) -> None:
    if on:
        win.view3d_panel.set_mode(mode)


def _follow(win: Shell, on: bool) -> None:
    win.view3d.follow = on
    win.view3d.redraw()


def _toolbar(win: Shell, review: Review, toggles: tuple[QtGui.QAction, ...]) -> QtWidgets.QComboBox:
    tb = QtWidgets.QToolBar("Playback", win)
    tb.setObjectName("toolbar_playback")
    win.addToolBar(QtCore.Qt.ToolBarArea.TopToolBarArea, tb)
    style, icons = win.style(), QtWidgets.QStyle.StandardPixmap
    for icon, tip, slot in (
        (icons.SP_MediaSkipBackward, "previous gap (P)", partial(review.step_gap, -1)),
        (icons.SP_MediaSeekBackward, "step back (Left)", partial(win.playback.step, -1)),
        (icons.SP_MediaPlay, "play / pause (Space)", win.playback.toggle),
        (icons.SP_MediaSeekForward, "step forward (Right)", partial(win.playback.step, 1)),
        (icons.SP_MediaSkipForward, "next gap (N)", partial(review.step_gap, 1)),
    ):
        a = tb.addAction(style.standardIcon(icon), tip)
        a.triggered.connect(slot)
    speed_box = QtWidgets.QComboBox()
    speed_box.addItems(SPEEDS)
    speed_box.setCurrentText("1x")
    speed_box.setToolTip("playback speed")
    speed_box.currentTextChanged.connect(lambda t: win.playback.set_speed(float(t.rstrip("x"))))
    tb.addWidget(QtWidgets.QLabel(" speed "))
    tb.addWidget(speed_box)
    tb.addSeparator()
    for a in toggles:
        tb.addAction(a)
    return speed_box


def _about() -> str:
    from mocapfill_gui import __version__
    from mocapfill_gui.core.paths import log_dir

    return (
        f"<b>mocapfill</b> {__version__}<br>Fill gaps in optical motion-capture takes and review every fill.<br><br>"
        "Data-driven fill after Baumann, Krüger, Zinke and Weber, "
        "<i>Filling long-time gaps of motion capture data</i>, VRIPHYS 2011.<br><br>"
        f"Log files (send them with a problem report): {log_dir()}"
    )
