"""Menus, toolbar and keyboard shortcuts of the main window."""

from __future__ import annotations

from functools import partial

from PySide6 import QtCore, QtGui, QtWidgets

from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.table import quality_light

SPEEDS = ["0.1x", "0.25x", "0.5x", "1x", "2x", "4x"]


def _action(win, menu, text: str, slot, shortcut=None, checkable: bool = False) -> QtGui.QAction:
    a = QtGui.QAction(text, win)
    if shortcut is not None:
        a.setShortcut(QtGui.QKeySequence(shortcut))
        a.setShortcutContext(QtCore.Qt.WindowShortcut)
    a.setCheckable(checkable)
    (a.toggled if checkable else a.triggered).connect(slot)
    if menu is not None:
        menu.addAction(a)
    win.addAction(a)  # shortcuts work while any child widget has focus
    return a


def build_menus(win) -> None:
    mb = win.menuBar()
    f = mb.addMenu("&File")
    _action(win, f, "&Open C3D…", win.open_take_dialog, QtGui.QKeySequence.Open)
    win.recent_menu = f.addMenu("Open &recent")
    _action(win, f, "Open &demo (synthetic)", win.open_demo)
    f.addSeparator()
    _action(win, f, "Open &prior database…", win.open_prior_dialog)
    _action(win, f, "&Build prior database…", win.build_prior_dialog)
    _action(win, f, "&Label map…", win.edit_label_map)
    f.addSeparator()
    win.export_action = _action(win, f, "&Export cleaned C3D…", win.export_dialog, "Ctrl+E")
    export_as = f.addMenu("Export &as")
    export_as.addAction(win.export_action)
    win.export_trc_action = _action(win, export_as, "&TRC for OpenSim…", partial(win.export_text_dialog, "trc"))
    win.export_csv_action = _action(win, export_as, "&CSV…", partial(win.export_text_dialog, "csv"))
    f.addSeparator()
    _action(win, f, "&Quit", win.close, QtGui.QKeySequence.Quit)

    e = mb.addMenu("&Edit")
    undo = win.undo_stack.createUndoAction(win, "&Undo")
    undo.setShortcut(QtGui.QKeySequence("Ctrl+Z"))
    redo = win.undo_stack.createRedoAction(win, "&Redo")
    redo.setShortcuts([QtGui.QKeySequence("Ctrl+Shift+Z"), QtGui.QKeySequence("Ctrl+Y")])
    for a in (undo, redo):
        e.addAction(a)
        win.addAction(a)
    win.undo_action, win.redo_action = undo, redo
    e.addSeparator()
    _action(win, e, "&Accept fill (whole group)", win.accept, "A")
    _action(win, e, "&Reject fill (whole group)", win.reject, "R")
    _action(win, e, "&Fill selected (whole group)", win.fill_selected, "F")
    e.addSeparator()
    _action(win, e, "Accept this gap only", win.accept_one, "Shift+A")
    _action(win, e, "Reject this gap only", win.reject_one, "Shift+R")
    _action(win, e, "Fill this gap only", win.fill_one, "Shift+F")
    e.addSeparator()
    _action(win, e, "Fill all &pending", win.fill_pending)
    _action(win, e, "Switch to the other candidate (A/B)", win.switch_candidate, "B")
    e.addSeparator()
    _action(win, e, "&Next gap", partial(win.step_gap, 1), "N")
    _action(win, e, "&Previous gap", partial(win.step_gap, -1), "P")
    e.addSeparator()
    win.cut_action = _action(win, e, "&Cut stretch (the frames picked with Ctrl+drag)", win.cut_stretch, "X")
    _action(win, e, "Accept the selected finding's fix", lambda *_: win.decide_findings("accepted"))
    _action(win, e, "Reject the selected finding", lambda *_: win.decide_findings("rejected"))

    v = mb.addMenu("&View")
    win.play_action = _action(win, v, "&Play / pause", win.playback.toggle, "Space")
    _action(win, v, "Step &back", partial(win.playback.step, -1), "Left")
    _action(win, v, "Step &forward", partial(win.playback.step, 1), "Right")
    win.loop_action = _action(win, v, "&Loop over selected gap", lambda on: win._set_loop(), "L", checkable=True)
    win.follow_action = _action(win, v, "F&ollow the actor", _follow(win), checkable=True)
    win.tests_action = _action(win, v, "Local &tests on the curves", win.show_local_tests, "T", checkable=True)
    win.tests_action.setIconText("local tests")
    n = v.addMenu("&Neighbour poses")
    group = QtGui.QActionGroup(win)
    win.neighbour_actions = {}
    for i, (mode, text) in enumerate((("overlay", "&Overlaid"), ("side", "&Side by side"), ("off", "&Hidden"))):
        a = _action(win, n, text, partial(_neighbours, win, mode), f"Ctrl+{i + 1}", checkable=True)
        a.setChecked(mode == "overlay")
        group.addAction(a)
        win.neighbour_actions[mode] = a
    win.view3d_panel.mode_changed.connect(lambda mode: win.neighbour_actions[mode].setChecked(True))
    thresholds = partial(quality_light.edit_thresholds, win, win.quality_light, win.settings)
    _action(win, v, "&Quality light thresholds…", lambda: thresholds())
    v.addSeparator()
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

    _toolbar(win)


def _neighbours(win, mode: str, on: bool) -> None:
    if on:
        win.view3d_panel.set_mode(mode)


def _follow(win):
    def set_follow(on: bool) -> None:
        win.view3d.follow = on
        win.view3d.redraw()

    return set_follow


def _toolbar(win) -> None:
    tb = QtWidgets.QToolBar("Playback", win)
    tb.setObjectName("toolbar_playback")
    win.addToolBar(QtCore.Qt.TopToolBarArea, tb)
    style = win.style()
    for icon, tip, slot in (
        (QtWidgets.QStyle.SP_MediaSkipBackward, "previous gap (P)", partial(win.step_gap, -1)),
        (QtWidgets.QStyle.SP_MediaSeekBackward, "step back (Left)", partial(win.playback.step, -1)),
        (QtWidgets.QStyle.SP_MediaPlay, "play / pause (Space)", win.playback.toggle),
        (QtWidgets.QStyle.SP_MediaSeekForward, "step forward (Right)", partial(win.playback.step, 1)),
        (QtWidgets.QStyle.SP_MediaSkipForward, "next gap (N)", partial(win.step_gap, 1)),
    ):
        a = tb.addAction(style.standardIcon(icon), tip)
        a.triggered.connect(slot)
    win.speed_box = QtWidgets.QComboBox()
    win.speed_box.addItems(SPEEDS)
    win.speed_box.setCurrentText("1x")
    win.speed_box.setToolTip("playback speed")
    win.speed_box.currentTextChanged.connect(lambda t: win.playback.set_speed(float(t.rstrip("x"))))
    tb.addWidget(QtWidgets.QLabel(" speed "))
    tb.addWidget(win.speed_box)
    tb.addSeparator()
    tb.addAction(win.loop_action)
    tb.addAction(win.follow_action)
    tb.addAction(win.tests_action)


def _about() -> str:
    from mocapfill_gui import __version__
    from mocapfill_gui.core.paths import log_dir

    return (
        f"<b>mocapfill</b> {__version__}<br>Fill gaps in optical motion-capture takes and review every fill.<br><br>"
        "Data-driven fill after Baumann, Krüger, Zinke and Weber, "
        "<i>Filling long-time gaps of motion capture data</i>, VRIPHYS 2011.<br><br>"
        f"Log files (send them with a problem report): {log_dir()}"
    )
