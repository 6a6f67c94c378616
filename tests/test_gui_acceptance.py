"""Defects found in the acceptance pass, each pinned by a test on the real takes: labels on
crowded timelines, takes with no points or no gaps, huge gaps, the table's frame columns,
shortcuts while typing, the status bar, load warnings and closing during a fill."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from gui_helpers import fill
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE
from timings import record

pytestmark = pytest.mark.gui


def visible_rows(timeline) -> tuple[float, float]:
    _, (y0, y1) = timeline.getPlotItem().getViewBox().viewRange()
    return y0, y1


def test_crowded_timeline_labels_every_row_and_scrolls_to_the_gap(qtbot, make_window, gui_env, vendor_path):
    w = make_window()
    assert w.files.open_take(vendor_path("Optotrak.c3d"))  # 54 markers, two never seen, a cut-short file
    tl = w.timeline
    qtbot.waitUntil(lambda: tl.label_step == 1 and tl._row_px() >= tl.row_min_px - 0.01, timeout=10000)  # whole
    y0, y1 = visible_rows(tl)
    assert y0 <= w.state.selected.marker <= y1  # the selected gap's row is in view
    assert "of 54" in tl.rows_note  # and the technician is told the rows scroll
    labels = w.state.take.canonical
    assert [labels[m] for m in tl.no_data] == ["Marker_52", "Marker_53"]
    assert tl._no_data.path().elementCount() > 0 and "2 without data" in w.status_take.text()
    # selecting a gap on a row scrolled out of view brings the row back
    tl.getPlotItem().getViewBox().setYRange(0, 10, padding=0)
    w.review.select_gap(w.state.session.gaps[0])
    y0, y1 = visible_rows(tl)
    assert y0 <= w.state.session.gaps[0].marker <= y1
    # the file says 1149 frames but holds 29: the technician must be told
    warn = [m for m in gui_env.messages if m[1] == "Take opened with warnings"]
    assert warn and "1149" in warn[0][2]


@pytest.mark.parametrize("name, note", [("Kistler.c3d", "no marker data"), ("85_12.c3d", "No gaps")])
def test_takes_without_points_or_gaps_open_cleanly(qtbot, make_window, gui_env, take_path, vendor_path, name, note):
    path = vendor_path(name) if name == "Kistler.c3d" else take_path(name)
    w = make_window()
    assert w.files.open_take(path), gui_env.messages
    assert w.timeline.empty_note.isVisible() and note in w.timeline.empty_note.text()
    assert not w.curves.region.isVisible()
    assert w.fill_flow.fill_selected() is None and w.state.session.gaps == []
    for key in (QtCore.Qt.Key_A, QtCore.Qt.Key_R, QtCore.Qt.Key_N, QtCore.Qt.Key_F):
        qtbot.keyClick(w, key)
    w.exports.export_dialog()
    assert gui_env.messages[-1][1] == "Nothing to export"
    assert not [m for m in gui_env.messages if m[0] == "error"]
    if name == "Kistler.c3d":
        assert w.table.threshold.suffix() == " mm"  # errors read in mm whatever the file says (never "unknown")


def test_a_huge_gap_keeps_the_curves_inside_the_take(qtbot, make_window, gui_env, take_path):
    w = make_window()
    w.files.open_take(take_path("01_01.c3d"))
    g = w.state.selected
    assert w.state.session.label(g) == "RBAC-1" and g.frames == 2623
    (x0, x1), _ = w.curves.plots[0].getViewBox().viewRange()
    assert x0 >= -1 and x1 <= w.state.take.n_frames + 1 and x1 - x0 >= g.frames
    assert w.curves.region.isVisible()
    w.menu_actions.loop.setChecked(True)
    a, b = w.playback.loop
    assert 0 <= a <= g.start and b == w.state.take.n_frames


def test_table_names_the_last_frame_and_undo_uses_the_same_numbers(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    model = w.table.model
    last, first = COLUMNS.index("Last"), COLUMNS.index("First")
    assert "Stop" not in COLUMNS
    tip = model.headerData(last, QtCore.Qt.Horizontal, QtCore.Qt.ToolTipRole)
    assert "inclusive" in tip and "numbered as in the file" in tip
    g = next(g for g in w.state.session.gaps if w.state.session.label(g) == "LELB")
    row = model.rows[g]
    f0 = w.state.take.first_frame  # 01_01.c3d numbers its first frame 40
    assert f0 == 40
    assert model.data(model.index(row, first)) == f0 + g.start and model.data(model.index(row, last)) == f0 + g.stop - 1
    w.review.select_gap(g)
    fill(qtbot, w, "linear")
    w.review.accept()
    assert w.undo_stack.undoText() == f"Accept LELB {f0 + g.start}..{f0 + g.stop - 1}"
    assert f"{f0 + g.start}..{f0 + g.stop - 1}" in w.timeline.describe(g)
    assert w.timeline.frame_axis.tickStrings([0.0], 1.0, 100)[0] == str(f0)  # the axis shows file numbers


def test_shortcuts_do_not_fire_while_typing_in_a_spin_box(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    g = next(g for g in w.state.session.gaps if w.state.session.label(g) == "LELB")
    w.review.select_gap(g)
    fill(qtbot, w, "linear")
    frame = w.playback.frame
    spin = w.table.threshold
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus, timeout=2000)
    editor = QtWidgets.QApplication.focusWidget()
    for key in (QtCore.Qt.Key_A, QtCore.Qt.Key_R, QtCore.Qt.Key_N, QtCore.Qt.Key_Space, QtCore.Qt.Key_F):
        qtbot.keyClick(editor, key)
    assert w.state.session.state(g) == CANDIDATE and w.state.selected == g and not w.playback.playing
    assert not w.fills.busy and w.playback.frame == frame
    w.table.view.setFocus()  # out of the spin box, A accepts again
    qtbot.keyClick(w.table.view, QtCore.Qt.Key_A)
    assert w.state.session.state(g) == ACCEPTED


def test_status_bar_keeps_the_take_facts_while_a_message_shows(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    w.statusBar().showMessage("a long message about something that just happened", 10000)
    qtbot.waitUntil(w.status_take.isVisible, timeout=10000)
    assert "01_01_cut" in w.status_take.text()
    assert w.status_counts.isVisible() and w.status_frame.isVisible()
    # every status field fits the default window (nothing cut off at the right)
    needed = sum(lab.sizeHint().width() for lab in (w.status_take, w.status_counts, w.status_frame))
    assert needed < w.width() - 250


def test_play_at_the_end_of_the_take_starts_again(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    w.playback.seek(w.state.take.n_frames - 1)
    shown: list[int] = []
    w.playback.frame_changed.connect(shown.append)
    w.playback.play()
    assert w.playback.playing
    qtbot.waitUntil(lambda: len(shown) >= 3, timeout=10000)
    w.playback.stop()
    # it jumped back to the first frame and went on from there (however busy the machine is)
    assert shown[0] == 0 and shown == sorted(shown) and shown[-1] < w.state.take.n_frames - 1


CLOSE_CHILD = """
import sys
from PySide6 import QtCore, QtWidgets
app = QtWidgets.QApplication([])
from mocapfill_gui.gui import dialogs
dialogs.message = lambda *a: print("MESSAGE", a[1:], flush=True)
from mocapfill_gui.gui.window.main_window import MainWindow
w = MainWindow()
w.show()
w.files.open_demo()
arm = [g for g in w.state.session.gaps if g.frames == 180]
def go():
    if sys.argv[1] == "fill":
        w.fill_flow.request_fill(arm)
    else:
        w.priors.build_prior(list(w.state.prior.paths), sys.argv[2])
    QtCore.QTimer.singleShot(300, w.close)
QtCore.QTimer.singleShot(100, go)
app.exec()
print("busy at exit", QtCore.QThreadPool.globalInstance().activeThreadCount(), flush=True)
"""


@pytest.mark.parametrize("work", ["fill", "build"])
@pytest.mark.slow
def test_closing_the_window_during_a_fill_or_a_prior_build_ends_cleanly(gui_env, work):
    cmd = [sys.executable, "-c", CLOSE_CHILD, work, str(gui_env.tmp / "db")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    assert "busy at exit 0" in p.stdout, p.stdout + p.stderr
    assert "Traceback" not in p.stderr and "MESSAGE" not in p.stdout, p.stdout + p.stderr


def test_fill_panel_sends_the_benchmarked_weights_and_keeps_them(qtbot, make_window, gui_env):
    from mocapfill_gui.engine.api import FillOptions

    d = FillOptions()
    w = make_window()
    opts = w.fill_panel.options()
    assert (opts.k, opts.w_pose, opts.w_motion, opts.w_smooth, opts.w_skeleton) == (
        d.k,
        d.w_pose,
        d.w_motion,
        d.w_smooth,
        d.w_skeleton,
    )
    panel = w.fill_panel
    panel.w_smooth.slider.setValue(panel.w_smooth.slider.maximum())
    assert panel.w_smooth.value() == panel.w_smooth.HIGH  # the slider reaches far past the default
    panel.w_motion.set_value(0.0)  # a term can be switched off
    assert panel.w_motion.value() == 0.0 and panel.w_motion.slider.value() == 0
    panel.w_pose.set_value(250.0)
    panel.w_skeleton.set_value(0.0)  # the fourth weight: the skeleton term off
    assert panel.options().w_skeleton == 0.0
    w.close()
    w2 = make_window(size=None)
    p2 = w2.fill_panel
    assert (p2.w_pose.value(), p2.w_motion.value(), p2.w_smooth.value(), p2.w_skeleton.value()) == (
        250.0,
        0.0,
        1e5,
        0.0,
    )
    p2.reset_defaults()
    assert p2.options().w_smooth == d.w_smooth and p2.options().w_skeleton == d.w_skeleton


def test_weights_clipped_by_the_old_sliders_are_not_restored(qtbot, make_window, gui_env):
    from mocapfill_gui.engine.api import FillOptions
    from mocapfill_gui.gui.settings import settings_path

    # a settings file as the release with the old 0..10 sliders left it (no version, no weights_version)
    s = QtCore.QSettings(str(settings_path()), QtCore.QSettings.Format.IniFormat)
    s.setValue("fill/w_smooth", 10.0)  # what the old 0..10 slider saved for the default 1000
    s.sync()
    w = make_window()
    assert w.fill_panel.w_smooth.value() == FillOptions().w_smooth


@pytest.mark.parametrize("size", [(1500, 920), (1024, 700)])
def test_table_shows_long_labels_and_the_quality_without_scrolling(qtbot, make_window, gui_env, vendor_path, size):
    w = make_window(size)
    w.files.open_take(vendor_path("Vicon.c3d"))  # labels like "arriere_gauche", "boite:gauche_ext"
    view = w.table.view

    def unscrolled() -> None:
        for name in ("State", "Quality", "Method"):
            col = COLUMNS.index(name)
            assert view.columnViewportPosition(col) + view.columnWidth(col) <= view.viewport().width(), name

    qtbot.waitUntil(unscrolled, timeout=10000)
    marker = COLUMNS.index("Marker")
    fm = view.fontMetrics()
    assert view.columnWidth(marker) >= min(fm.horizontalAdvance("arriere_gauche") + 8, 60)
    # a label the column cuts is cut in the middle (the two sides of the box still differ) and
    # shown whole in its tooltip
    proxy = w.table.proxy
    row = max(range(proxy.rowCount()), key=lambda r: fm.horizontalAdvance(str(proxy.index(r, marker).data())))
    index = proxy.index(row, marker)
    longest = str(index.data())
    option = QtWidgets.QStyleOptionViewItem()
    view.itemDelegate().initStyleOption(option, index)
    assert option.textElideMode == QtCore.Qt.ElideMiddle
    rect = view.visualRect(index)
    if fm.horizontalAdvance(longest) > rect.width() - 8:
        option.rect = rect
        tip = QtGui.QHelpEvent(QtCore.QEvent.ToolTip, rect.center(), view.viewport().mapToGlobal(rect.center()))
        assert view.itemDelegate().helpEvent(tip, view, option, index)
        assert QtWidgets.QToolTip.text().startswith(longest)


def test_export_does_not_suggest_a_folder_marked_read_only(
    qtbot, make_window, gui_env, vendor_path, take_copy_in, monkeypatch
):
    from mocapfill_gui.gui import dialogs

    take = take_copy_in(vendor_path("Vicon.c3d"), "read_only")
    take.parent.chmod(0o555)  # marked read-only, as a shared data folder is (root could still write it)
    w = make_window()
    w.files.open_take(take)
    g = next(g for g in w.state.session.gaps if 0 < g.start and g.stop < w.state.take.n_frames)
    w.review.select_gap(g)
    fill(qtbot, w, "linear")
    w.review.accept()
    asked = []
    monkeypatch.setattr(
        dialogs, "choose_save_file", lambda parent, title, suggestion, filters: asked.append(suggestion) or ""
    )
    w.exports.export_dialog()
    assert asked and not asked[0].startswith(str(take.parent)), asked


def test_auto_says_what_it_chose_and_its_test_error(qtbot, make_window, gui_env, vendor_path):
    w = make_window()
    w.files.open_take(vendor_path("Vicon.c3d"))
    knee = next(g for g in w.state.session.gaps if 0 < g.start and g.stop < w.state.take.n_frames and g.frames > 3)
    w.review.select_gap(knee)
    [outcome] = fill(qtbot, w, "auto", timeout=60000)
    chosen = outcome.method.split(":", 1)[1]
    assert outcome.method.startswith("auto:") and f"({chosen} 1)" in w.statusBar().currentMessage()
    title = w.curves.full_title  # on the title line, or in its tooltip where the line is cut
    assert outcome.error_range is not None  # the title says the range the table shows (Vicon.c3d is in mm)
    assert outcome.method in title and f"error {outcome.error_range.marker.short()} mm" in title
    model = w.table.model
    row = model.rows[knee]
    assert model.data(model.index(row, COLUMNS.index("Method"))) == outcome.method
    assert "RMS error" in model.data(model.index(row, COLUMNS.index("Quality")), QtCore.Qt.ToolTipRole)


def test_demo_labels_every_marker_row_in_view_at_the_default_size(qtbot, make_window, gui_env):
    w = make_window()  # 1500 x 920, the size a first start opens with
    w.files.open_demo()
    tl = w.timeline
    g = w.state.selected

    def rows_labelled_and_the_gap_in_view():
        y0, y1 = visible_rows(tl)
        assert tl.label_step == 1 and tl._row_px() >= tl.row_min_px - 0.01  # every row shown has its label
        assert y0 <= g.marker <= y1  # the gap under review among them
        assert tl.rows_note == "" or f"of {len(tl.labels)}" in tl.rows_note  # the rest scroll, and it says so

    qtbot.waitUntil(rows_labelled_and_the_gap_in_view, timeout=10000)


def test_cancel_stops_a_prior_database_build(qtbot, make_window, gui_env, tmp_path):
    w = make_window()
    w.files.open_demo()
    assert w.fill_panel.progress.text() == "idle"
    out = tmp_path / "db"
    call = w.priors.build_prior(list(w.state.prior.paths) * 8, str(out))  # 32 takes: long enough to cancel
    assert w.fill_panel.cancel_btn.isEnabled()
    with qtbot.waitSignal(call.cancelled, timeout=30000):
        qtbot.mouseClick(w.fill_panel.cancel_btn, QtCore.Qt.LeftButton)
    assert not w.fill_panel.cancel_btn.isEnabled() and w.fill_panel.progress.format() == "idle"
    assert not (out / "manifest.json").exists() and "cancelled" in w.statusBar().currentMessage()
    assert not [m for m in gui_env.messages if m[0] == "error"]


def test_the_last_take_asked_for_is_the_one_that_opens(qtbot, make_window, gui_env, take_path, vendor_path):
    w = make_window()
    slow, quick = take_path("85_12.c3d"), vendor_path("Optotrak.c3d")
    first = w.files.open_take(slow, background=True)
    arrived = []  # the earlier read's result, whenever it comes (before or after the later one's)
    first.signals.finished.connect(lambda _job, _take: arrived.append(True))  # superseded: heard here only
    with qtbot.waitSignal(w.take_opened, timeout=60000):
        w.files.open_take(quick, background=True)
    qtbot.waitUntil(lambda: bool(arrived), timeout=60000)  # it arrived, and was dropped
    assert first.job.stop.is_set() is False  # it ran to the end; only its result was ignored
    assert w.state.take.path == quick and w.windowTitle().startswith("Optotrak")


def test_a_42_marker_take_labels_every_row(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    qtbot.waitUntil(lambda: w.timeline.label_step == 1, timeout=10000)


def test_deciding_in_a_filtered_table_moves_on_to_the_next_row(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    w.fill_panel.method.setCurrentText("linear")
    with qtbot.waitSignal(w.fill_done, timeout=30000):
        w.fill_flow.fill_pending()
    w.table.filter.setCurrentText("pending (unfilled + candidate)")
    order = w.table.visible_gaps()
    first = next(i for i, g in enumerate(order) if w.state.session.state(g) == CANDIDATE)
    w.review.select_gap(order[first])
    w.table.view.setFocus()
    qtbot.keyClick(w.table.view, QtCore.Qt.Key_A)
    assert w.state.session.state(order[first]) == ACCEPTED
    # the row that took its place is selected, highlighted and shown, not an earlier one
    assert w.state.selected == order[first + 1] and w.table.selected_gaps() == [order[first + 1]]
    assert w.curves.gap == order[first + 1]


@pytest.mark.slow
def test_the_chosen_prior_is_remembered_but_not_the_demos(qtbot, make_window, gui_env, cut_take, take_path):
    prior = str(take_path("85_02.c3d"))
    w = make_window()
    w.files.open_demo()
    w.close()
    assert make_window().state.prior.paths is None  # the demo's own prior stays with the demo
    w = make_window()
    w.files.open_take(cut_take)
    with qtbot.waitSignal(w.prior_checked, timeout=60000):
        w.priors.set_prior([prior])
    w.files.open_demo()
    w.files.open_take(cut_take)  # leaving the demo brings the technician's prior back
    assert w.state.prior.paths == [prior]
    w.close()
    w2 = make_window()
    assert w2.state.prior.paths == [prior] and "85_02" in w2.fill_panel.prior_label.text()


def test_dragging_the_playhead_past_the_end_leaves_it_on_the_last_frame(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    line = w.timeline.playhead
    line.setValue(w.state.take.n_frames + 80.4)  # what a drag past the right edge leaves
    line.sigDragged.emit(line)
    line.sigPositionChangeFinished.emit(line)
    assert w.playback.frame == w.state.take.n_frames - 1 and line.value() == w.state.take.n_frames - 1
    assert (
        f"frame {w.state.take.frame_number(w.state.take.n_frames - 1)} of" in w.status_frame.text()
    )  # the file's numbers


@pytest.mark.slow
def test_a_100_marker_100k_frame_take_opens_and_reviews_quickly(qtbot, make_window, gui_env, artifacts):
    import time
    from pathlib import Path
    from types import SimpleNamespace

    import numpy as np

    from mocapfill_gui.engine.api import GapFill
    from mocapfill_gui.engine.fill_meta import Family, MethodRef
    from mocapfill_gui.gui.undo import push
    from mocapfill_gui.review.session import ReviewSession, SetCandidates
    from test_gui_timeline import F, M, synthetic_gaps

    gaps = synthetic_gaps()  # 20,000 gaps
    t = np.arange(F)[:, None, None] / 120.0
    pos = 1000.0 + 300.0 * np.sin(t * (0.5 + np.arange(M)[None, :, None] / 50) + np.arange(3))
    for g in gaps:
        pos[g.start : g.stop, g.marker] = np.nan
    labels = [f"M{i:03d}" for i in range(M)]
    take = SimpleNamespace(
        positions=pos,
        canonical=labels,
        labels=labels,
        n_frames=F,
        n_markers=M,
        rate=120.0,
        units="mm",
        name="big",
        path=Path("/synthetic/big.c3d"),
        fill_context=lambda: None,
        first_frame=1,
        subject_of=[""] * M,
        display_labels=labels,
        subject_names=[],
        multi_subject=False,
        frame_number=lambda i: 1 + i,
    )
    take.edited = lambda edits: take  # a take without findings: nothing to edit
    session = ReviewSession(str(take.path), "0" * 64, gaps, labels, F, 120.0)
    w = make_window()
    times = {}
    t0 = time.perf_counter()
    w.take_view.set_take(take, session, None)
    times["open_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    push(
        w.undo_stack,
        session,
        SetCandidates(
            session,
            [
                GapFill(g, np.zeros((g.frames, 3)), MethodRef.of("linear", Family.CLASSIC), quality=1.0)
                for g in gaps[::3]
            ],
        ),
    )
    times["fill_6667_s"] = time.perf_counter() - t0
    for name, key in (("next_s", QtCore.Qt.Key_N), ("accept_s", QtCore.Qt.Key_A)):
        w.review.select_gap(gaps[3])  # a candidate
        t0 = time.perf_counter()
        qtbot.keyClick(w, key)
        times[name] = time.perf_counter() - t0
    assert session.state(gaps[3]) == ACCEPTED
    t0 = time.perf_counter()
    w.review.accept_better(2.0, split=True)  # every third gap has a fill: their groups are judged marker by marker
    times["accept_better_s"] = time.perf_counter() - t0
    assert len(session.gaps_in(ACCEPTED)) == len(gaps[::3])
    record("big_take", **times)


def test_undo_brings_the_gap_it_changed_into_view(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    elbow = next(g for g in w.state.session.gaps if w.state.session.label(g) == "LELB")
    knee = next(g for g in w.state.session.gaps if w.state.session.label(g) == "RKNE")
    w.review.select_gap(elbow)
    fill(qtbot, w, "linear")
    w.review.accept()
    w.review.select_gap(knee)  # the technician moved on
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    assert w.state.session.state(elbow) == CANDIDATE
    assert w.state.selected == elbow and w.table.selected_gaps() == [elbow] and w.curves.gap == elbow
    w.review.select_gap(knee)
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier | QtCore.Qt.ShiftModifier)
    assert w.state.session.state(elbow) == ACCEPTED and w.state.selected == elbow


def test_a_recent_file_that_is_gone_leaves_the_menu(qtbot, make_window, gui_env, cut_take, take_path):
    import shutil

    copy = gui_env.tmp / "gone.c3d"
    shutil.copy(cut_take, copy)
    w = make_window()
    assert w.files.open_take(copy) and w.files.open_take(cut_take)
    copy.unlink()
    [action] = [a for a in w.menu_actions.recent_menu.actions() if a.text() == str(copy)]
    action.trigger()
    qtbot.waitUntil(lambda: bool(gui_env.messages) and gui_env.messages[-1][1] == "Cannot open take", timeout=20000)
    assert "removed from the recent files" in gui_env.messages[-1][2]
    assert [a.text() for a in w.menu_actions.recent_menu.actions()] == [str(cut_take)]
    assert w.state.take.path == cut_take  # the open take stays


def test_first_start_gives_the_gap_table_room_for_the_demos_gaps(qtbot, make_window, gui_env):
    from mocapfill_gui.gui.window.main_window import MainWindow

    w = MainWindow()  # no saved geometry: the first-start layout
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    w.files.open_demo()
    assert len(w.state.session.gaps) == 15

    def rows() -> int:
        return w.table.view.viewport().height() // w.table.row_height()

    qtbot.waitUntil(lambda: rows() >= w.table.proxy.rowCount(), timeout=10000)  # a group is one row
    rows = rows()
    w.table.view.expandAll()
    assert rows >= 12, rows  # and expanded, nearly all of its markers show too


def test_the_3d_view_marks_the_marker_under_review(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    elbow = next(g for g in w.state.session.gaps if w.state.session.label(g) == "LELB")
    w.review.select_gap(elbow)
    w.playback.seek(elbow.start + 10)
    assert w.view3d.selected_marker == elbow.marker and not w.view3d.highlight_shown  # missing: nothing to mark
    fill(qtbot, w, "linear")
    assert w.view3d.highlight_shown  # the candidate's position is marked
    w.playback.seek(elbow.start - 30)
    assert w.view3d.highlight_shown  # and the real marker before the gap
