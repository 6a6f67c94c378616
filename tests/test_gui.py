"""The review window end to end on a real take: open, select, fill in the worker, decide,
undo/redo, export, reopen. Runs under Xvfb (pytest-xvfb) with Mesa GL."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from PySide6 import QtCore

from conftest import GUI_CUTS
from gui_helpers import click_gap, fill, save_shot
from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED

pytestmark = pytest.mark.gui
REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_review_round_trip_on_a_real_take(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    take = load_take(cut_take)
    expected = find_gaps(take.positions).gaps
    drawn = w.timeline.drawn_gaps()
    assert sorted(drawn[UNFILLED]) == sorted(expected) and not drawn[CANDIDATE]
    assert w.timeline.path_counts()[UNFILLED] == len(expected)
    assert w.table.model.rowCount() == len(expected)
    assert "01_01_cut" in w.status_take.text() and "120 Hz" in w.status_take.text()

    elbow = next(g for g in expected if take.canonical[g.marker] == "LELB")
    click_gap(qtbot, w.timeline, elbow)
    assert w.state.selected == elbow and w.table.selected_gaps() == [elbow]
    assert w.curves.marker == elbow.marker

    outcomes = fill(qtbot, w, "linear")
    assert w.state.session.state(elbow) == CANDIDATE and len(outcomes) == 1
    assert w.timeline.drawn_gaps()[CANDIDATE] == [elbow]
    first = w.state.session.entry(elbow).candidate.values.copy()

    # changing a weight and filling again replaces the candidate; undo brings the first back
    w.fill_panel.w_smooth.set_value(3.0)
    fill(qtbot, w, "spline")
    assert w.state.session.entry(elbow).candidate.method == "spline"
    w.undo_stack.undo()
    assert w.state.session.entry(elbow).candidate.method == "linear"
    assert np.array_equal(w.state.session.entry(elbow).candidate.values, first)

    w.setFocus()
    qtbot.keyClick(w, QtCore.Qt.Key_A)
    assert w.state.session.state(elbow) == ACCEPTED
    assert elbow in w.timeline.drawn_gaps()[ACCEPTED]
    assert w.state.display.filled[elbow.start : elbow.stop, elbow.marker].all()
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    assert w.state.session.state(elbow) == CANDIDATE
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier | QtCore.Qt.ShiftModifier)
    assert w.state.session.state(elbow) == ACCEPTED

    knee = next(g for g in expected if take.canonical[g.marker] == "RKNE")
    w.review.select_gap(knee)
    fill(qtbot, w, "linear")
    qtbot.keyClick(w, QtCore.Qt.Key_R)
    assert w.state.session.state(knee) == REJECTED and w.view3d.filled[knee.start, knee.marker] == False  # noqa: E712

    save_shot(w, "review_real_take.png")

    out = gui_env.tmp / "out" / "01_01_cleaned.c3d"
    out.parent.mkdir()
    report = w.exports.export_to(out)
    assert report is not None and report.gaps == 1 and report.samples == elbow.frames
    assert gui_env.questions and "no decision" in gui_env.questions[0][1]  # warned about pending gaps
    back = ezc3d.c3d(str(out))["data"]["points"]  # (4, M, F)
    xyz = np.transpose(back[:3], (2, 1, 0))
    np.testing.assert_allclose(xyz[elbow.start : elbow.stop, elbow.marker], first, atol=1e-3)
    assert np.isnan(xyz[knee.start : knee.stop, knee.marker]).all()
    assert gui_env.messages[-1][1] == "Exported"

    # reopening the take (a fresh window) restores every decision and candidate
    w2 = make_window()
    assert w2.files.open_take(cut_take)
    assert w2.state.session.state(elbow) == ACCEPTED and w2.state.session.state(knee) == REJECTED
    np.testing.assert_array_equal(w2.state.session.entry(elbow).candidate.values, first)
    assert elbow in w2.timeline.drawn_gaps()[ACCEPTED]


def test_export_never_overwrites_the_input_without_confirmation(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    g = w.state.session.gaps[0]
    w.review.select_gap(g)
    fill(qtbot, w, "linear")
    w.review.accept()
    before = cut_take.read_bytes()
    gui_env.answer = False
    assert w.exports.export_to(cut_take, checked=True) is None
    assert cut_take.read_bytes() == before
    assert "ORIGINAL" in gui_env.questions[-1][1]


def test_next_previous_and_accept_better_than(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    order = w.table.visible_gaps()
    w.review.select_gap(order[0])
    qtbot.keyClick(w, QtCore.Qt.Key_N)
    assert w.state.selected == order[1]
    qtbot.keyClick(w, QtCore.Qt.Key_P)
    assert w.state.selected == order[0]
    with qtbot.waitSignal(w.fill_done, timeout=30000):
        w.fill_panel.method.setCurrentText("linear")
        w.fill_flow.fill_pending()
    cands = w.state.session.gaps_in(CANDIDATE)
    assert cands
    # each of these gaps is alone: it is judged by the upper end of its own error range
    assert all(len(w.state.session.group_of(g)) == 1 and w.state.session.entry(g).candidate.error_range for g in cands)
    uppers = {g: w.state.session.entry(g).candidate.error_range.marker.high for g in cands}
    cut = sorted(uppers.values())[len(uppers) // 2] + 1e-9
    w.review.accept_better(cut, split=False)
    assert sorted(w.state.session.gaps_in(ACCEPTED)) == sorted(g for g in cands if uppers[g] < cut)
    w.table.filter.setCurrentText("accepted")
    assert w.table.proxy.rowCount() == len(w.state.session.gaps_in(ACCEPTED))
    qtbot.keyClick(w, QtCore.Qt.Key_F1)
    assert gui_env.messages[-1][1] == "Keyboard shortcuts" and "Space" in gui_env.messages[-1][2]


def test_bad_file_and_wrong_prior_give_messages_and_keep_the_work(
    qtbot, make_window, gui_env, cut_take, vendor_path, tmp_path
):
    w = make_window()
    w.files.open_take(cut_take)
    g = w.state.session.gaps[0]
    w.review.select_gap(g)
    fill(qtbot, w, "linear")
    bad = tmp_path / "table.c3d"
    bad.write_text("frame,x,y,z\n1,2,3,4\n")
    assert not w.files.open_take(bad)
    assert gui_env.messages[-1][0] == "error" and "table.c3d" in gui_env.messages[-1][2]
    assert w.state.session.state(g) == CANDIDATE and w.state.take.path == cut_take
    # a prior with another marker set is refused with a reason: one line, no dialog
    shown = len(gui_env.messages)
    with qtbot.waitSignal(w.prior_checked, timeout=30000):
        w.priors.set_prior([str(vendor_path("Vicon.c3d"))])
    assert len(gui_env.messages) == shown
    note = w.fill_panel.prior_note.text()
    assert "this prior take uses a 51-marker set" in note and "the take shares 1 of its markers" in note
    assert note in w.statusBar().currentMessage() and w.fill_panel.prior_note.isVisible()
    assert w.state.prior.paths is None


@pytest.mark.slow
def test_command_line_opens_a_take_with_a_prior(gui_env, cut_take, take_path):
    import subprocess
    import sys

    env = dict(os.environ, MOCAPFILL_SMOKE_EXIT_MS="300")
    cmd = [sys.executable, "-m", "mocapfill_gui", str(cut_take), "--prior", str(take_path("85_02.c3d"))]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "01_01_cut - mocapfill" in p.stdout and f"gaps: {len(GUI_CUTS) + 3}" in p.stdout, p.stdout + p.stderr


def test_settings_and_recent_files_persist(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    w.resize(700, 500)
    w.fill_panel.k.setValue(7)
    qtbot.waitUntil(lambda: (w.width(), w.height()) != (1500, 920), timeout=10000)  # the resize is through
    size = (w.width(), w.height())
    w.close()
    w2 = make_window(size=None)
    assert w2.fill_panel.k.value() == 7
    assert abs(w2.width() - size[0]) <= 4 and abs(w2.height() - size[1]) <= 4
    assert [a.text() for a in w2.menu_actions.recent_menu.actions()] == [str(cut_take)]


def test_drop_a_c3d_file_opens_it_in_the_background(qtbot, make_window, cut_take):
    from PySide6 import QtGui

    w = make_window()
    mime = QtCore.QMimeData()
    mime.setUrls([QtCore.QUrl.fromLocalFile(str(cut_take))])
    ev = QtGui.QDropEvent(
        QtCore.QPointF(50, 50), QtCore.Qt.CopyAction, mime, QtCore.Qt.LeftButton, QtCore.Qt.NoModifier
    )
    with qtbot.waitSignal(w.take_opened, timeout=30000):
        w.dropEvent(ev)
        assert w.state.take is None  # still reading; the window stays responsive
    assert w.state.take.path == cut_take


def test_background_open_of_a_bad_file_is_a_message(qtbot, make_window, gui_env, tmp_path):
    w = make_window()
    bad = tmp_path / "half.c3d"
    bad.write_bytes(b"\x02\x50" + b"\x00" * 300)
    call = w.files.open_take(bad, background=True)
    qtbot.waitUntil(lambda: bool(gui_env.messages), timeout=30000)
    assert gui_env.messages[-1][1] == "Cannot open take" and "half.c3d" in gui_env.messages[-1][2]
    assert w.state.take is None and call is not None


def test_donors_are_ranked_for_the_selected_gap_and_used(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    elbow = next(g for g in w.state.session.gaps if w.state.session.labels[g.marker] == "LELB")
    w.review.select_gap(elbow)
    w.fill_panel.method.setCurrentText("rigid")
    items = [w.fill_panel.donors.item(i) for i in range(w.fill_panel.donors.count())]
    ranked = [i.data(QtCore.Qt.UserRole) for i in items]
    assert "LELB" not in ranked and len(ranked) >= 3 and "(" in items[0].text()
    for item in items[:3]:
        item.setSelected(True)
    assert w.fill_panel.options().donors == tuple(ranked[:3])
    outcomes = fill(qtbot, w, "rigid")
    assert w.state.session.entry(elbow).candidate.donors == tuple(ranked[:3]), outcomes


def test_a_failed_fill_is_reported_and_changes_nothing(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    w.files.open_take(cut_take)
    g = w.state.selected
    w.fill_panel.own_take.setChecked(False)  # prior fill with no prior at all
    fill(qtbot, w, "prior")
    assert gui_env.messages[-1][1] in ("Fill failed", "Nothing filled"), gui_env.messages
    assert "prior" in gui_env.messages[-1][2], gui_env.messages
    assert w.state.session.state(g) == UNFILLED and w.undo_stack.count() == 0


@pytest.mark.slow
def test_prior_fill_on_a_real_take_shows_the_database_poses(qtbot, make_window, gui_env, cut_take, take_path):
    w = make_window()
    w.files.open_take(cut_take)
    with qtbot.waitSignal(w.prior_checked, timeout=60000) as checked:
        w.priors.set_prior([str(take_path("85_02.c3d"))])  # another actor, same marker set
    assert checked.args == [True], gui_env.messages
    elbow = next(g for g in w.state.session.gaps if w.state.session.labels[g.marker] == "LELB")
    w.review.select_gap(elbow)
    w.fill_panel.k.setValue(8)
    [outcome] = fill(qtbot, w, "prior", timeout=90000)
    assert outcome.method == "prior", getattr(outcome, "reason", outcome)
    trace = outcome.neighbours.posed()  # the GUI's fills leave poses for later
    assert trace.poses.shape[:2] == (elbow.frames, 8) and any("85_02" in s for s in trace.sources)
    w.playback.seek(elbow.start + elbow.frames // 2)
    qtbot.waitUntil(lambda: w.view3d.neighbour_count == 8, timeout=10000)
    save_shot(w, "review_real_take_prior.png")


GUI_CHILD = """
import sys
from PySide6 import QtCore, QtWidgets
app = QtWidgets.QApplication([])
from mocapfill_gui.gui import dialogs
dialogs.message = lambda *a: print("MESSAGE", a[1:], flush=True)
dialogs.ask = lambda *a, **k: True
from mocapfill_gui.gui.window.main_window import MainWindow
w = MainWindow()
w.show()
w.files.open_take(sys.argv[1])
gaps = sorted(w.state.session.gaps, key=lambda g: g.start)
inner = [g for g in gaps if 0 < g.start and g.stop < w.state.take.n_frames]
w.fill_panel.method.setCurrentText("linear")
def filled(outcomes):
    w.review.select_gap(inner[0]); w.review.accept()
    w.review.select_gap(inner[1]); w.review.reject()
    print("decided", inner[0].key, inner[1].key, flush=True)
w.fill_done.connect(filled)
w.fill_flow.request_fill(inner[:2])
app.exec()
"""


@pytest.mark.slow
def test_a_killed_window_loses_no_decision(qtbot, make_window, gui_env, cut_take):
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-c", GUI_CHILD, str(cut_take)], stdout=subprocess.PIPE, text=True, env=dict(os.environ)
    )
    try:
        line = ""
        for line in proc.stdout:
            if line.startswith("decided"):
                break
        assert line.startswith("decided"), line
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    accepted, rejected = (Gap.from_key(k) for k in line.split()[1:])
    w = make_window()
    w.files.open_take(cut_take)
    assert w.state.session.state(accepted) == ACCEPTED and w.state.session.state(rejected) == REJECTED
    assert w.state.session.entry(accepted).candidate.method == "linear"
    assert w.state.display.filled[accepted.start : accepted.stop, accepted.marker].all()


def test_opening_a_take_loads_the_fill_methods_in_the_pool(qtbot, make_window, gui_env, cut_take, monkeypatch):
    # the first fill of a session would pay the methods' imports; the window starts them in the
    # pool as soon as a take is shown, never in the GUI thread
    from mocapfill_gui import engine

    ran: list[threading.Thread] = []
    monkeypatch.setattr(engine, "all_loaded", lambda: False)
    monkeypatch.setattr(engine, "load_all", lambda: ran.append(threading.current_thread()))
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    qtbot.waitUntil(lambda: bool(ran), timeout=5000)
    assert len(ran) == 1 and ran[0] is not threading.main_thread()
