"""The fill flow through the real window: a body part filled and decided as one group,
results shown while auto still refines them, and a cancel that leaves the session as it was."""

from __future__ import annotations

import itertools
import threading
import time

import pytest
from PySide6 import QtCore

from gui_helpers import click_gap, save_shot
from helpers import write_with_gaps
from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.evaluation import BODY_PARTS
from mocapfill_gui.gui import workers
from mocapfill_gui.gui.table.models import GROUP_ROLE, REFINING
from mocapfill_gui.review import ranges
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED
from timings import record

pytestmark = pytest.mark.gui
ARMS = (1200, 1440)  # a 2 s both-arms dropout in 01_01


@pytest.fixture
def arms_take(shared_take, tmp_path):
    real = shared_take("01_01.c3d")
    cuts = [(real.canonical.index(m), *ARMS) for m in BODY_PARTS["both arms"]]
    folder = tmp_path / "takes"
    folder.mkdir()
    return write_with_gaps(real, cuts, folder / "01_01_arms.c3d")


def _arms(w):
    return [g for g in w.state.session.gaps if (g.start, g.stop) == ARMS]


def _entries(w):
    return {g: (e.candidate, e.candidate_id, e.decision, e.note) for g, e in w.state.session.entries.items()}


def test_a_body_part_is_filled_shown_and_decided_as_one(qtbot, make_window, gui_env, arms_take):
    w = make_window()
    assert w.files.open_take(arms_take), gui_env.messages
    arms = _arms(w)
    assert len(arms) == 14 and sorted(w.state.session.group_of(arms[0])) == sorted(arms)
    elbow = next(g for g in arms if w.state.session.label(g) == "LELB")
    click_gap(qtbot, w.timeline, elbow)
    assert w.state.selected == elbow and sorted(w.timeline.selection) == sorted(arms)  # the timeline shows the group
    assert sorted(w.view3d.selected_group + [w.view3d.selected_marker]) == sorted(g.marker for g in arms)
    row = w.table.view.currentIndex()  # the table's current row is the group's one row
    assert len(w.table.proxy.data(row, GROUP_ROLE)) == 14 and w.table.proxy.rowCount(row) == 14

    w.fill_panel.method.setCurrentText("linear")
    with qtbot.waitSignal(w.fill_done, timeout=30000):
        qtbot.keyClick(w, QtCore.Qt.Key_F)  # F on one marker fills its whole group
    assert all(w.state.session.state(g) == CANDIDATE for g in arms) and w.undo_stack.count() == 1
    # one figure for the group besides each marker's
    q = w.state.session.group_quality(arms)
    assert q is not None and min(w.state.session.entry(g).candidate.quality for g in arms) <= q
    quality = w.table.proxy.index(row.row(), 5)
    group = ranges.group_range(w.state.session, arms)  # the group's error range as one unit, in mm
    assert group is not None and w.table.proxy.data(quality) == group.short(w.state.fill_context().to_mm)

    wrist = next(g for g in arms if w.state.session.label(g) == "RWRA")
    w.review.select_gap(wrist)
    w.fill_panel.method.setCurrentText("spline")
    with qtbot.waitSignal(w.fill_done, timeout=30000) as done:
        qtbot.keyClick(w, QtCore.Qt.Key_F, QtCore.Qt.ShiftModifier)  # Shift+F: just this marker
    assert [o.gap for o in done.args[0]] == [wrist]
    assert (
        w.state.session.entry(wrist).candidate.method == "spline"
        and w.state.session.entry(elbow).candidate.method == "linear"
    )

    qtbot.keyClick(w, QtCore.Qt.Key_A)  # A: the whole group, one undoable step
    assert all(w.state.session.state(g) == ACCEPTED for g in arms)
    assert w.undo_stack.undoText() == "Accept 14 gaps"
    qtbot.keyClick(w, QtCore.Qt.Key_R, QtCore.Qt.ShiftModifier)  # Shift+R: only the selected marker
    assert w.state.session.state(wrist) == REJECTED and sum(w.state.session.state(g) == ACCEPTED for g in arms) == 13
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    assert all(w.state.session.state(g) == CANDIDATE for g in arms)
    w.table.group_box.setChecked(False)  # flat: one row per gap
    assert w.table.proxy.rowCount() == len(w.state.session.gaps)


@pytest.mark.slow
def test_auto_shows_classic_candidates_first_and_refines_them(qtbot, make_window, gui_env, arms_take, take_path):
    w = make_window()
    assert w.files.open_take(arms_take), gui_env.messages
    w.priors.set_prior([str(take_path(n)) for n in ("85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d")], check=False)
    arms = _arms(w)
    w.review.select_gap(arms[0])
    w.fill_panel.method.setCurrentText("auto")
    seen = []
    progress = []
    w.fills.partial.connect(lambda req, outs, settled: seen.append((w.fills.busy, [o.method for o in outs])))
    w.fills.progress.connect(lambda f, m: progress.append((time.perf_counter(), f, m)))

    def refining_shown():
        state = w.table.proxy.index(w.table.view.currentIndex().row(), 4)
        return REFINING in str(w.table.proxy.data(state))

    shown_while_running = []

    def step(_i):
        shown_while_running.append((w.fills.busy, refining_shown()))
        if len(shown_while_running) == 1:
            save_shot(w, "refining.png")  # classic candidates in, the prior still being tested

    w.undo_stack.indexChanged.connect(step)
    t0 = time.perf_counter()
    with qtbot.waitSignal(w.fill_done, timeout=120000) as done:
        w.fill_flow.fill_selected()
    total = time.perf_counter() - t0
    req_first = seen and seen[0]
    # the classic choice arrived while auto was still working, and the table said so
    assert req_first and req_first[0] and all(m.startswith("auto:") for m in req_first[1])
    assert shown_while_running[0] == (True, True)
    final = done.args[0]
    assert all(o.method == "auto:prior" for o in final)  # the prior beats every classic fill on two arms
    assert [w.undo_stack.text(i).split(" ")[0] for i in range(w.undo_stack.count())] == ["Fill", "Refine"]
    assert not refining_shown()
    w.undo_stack.undo()  # the refinement is one step: back to the classic candidates
    assert all(w.state.session.entry(g).candidate.method.startswith("auto:") for g in arms)
    assert all(w.state.session.entry(g).candidate.method != "auto:prior" for g in arms)
    # progress: a real fraction, never going back, with the stage in words, at least twice a second
    fractions = [f for _t, f, _m in progress]
    assert fractions == sorted(fractions) and any("testing prior" in m for _t, _f, m in progress)
    gaps_between = [b - a for (a, _f, _m), (b, _g, _n) in itertools.pairwise(progress)]
    record("gui_auto_group", total_s=total, longest_progress_gap_s=max(gaps_between), updates=len(progress))


def test_fill_all_pending_shows_the_first_candidates_quickly_and_cancel_takes_them_back(
    qtbot, make_window, gui_env, vendor_path, monkeypatch
):
    w = make_window()
    assert w.files.open_take(vendor_path("Vicon.c3d")), gui_env.messages
    w.fill_panel.method.setCurrentText("auto")
    before = _entries(w)
    count, index = w.undo_stack.count(), w.undo_stack.index()
    # The engine is held right after it hands over its first candidates, until Cancel has been
    # pressed: the fill is still running when the test cancels it, however fast or slow the
    # machine (on a loaded one the whole fill could otherwise end first).
    released, held = threading.Event(), threading.Event()
    hand_over = workers.Job.emit_partial

    def hand_over_then_hold(job, payload):
        hand_over(job, payload)
        if not held.is_set() and any(isinstance(o, GapFill) for o in payload[0]):
            held.set()
            released.wait(120)

    monkeypatch.setattr(workers.Job, "emit_partial", hand_over_then_hold)
    t0 = time.perf_counter()
    w.fill_flow.fill_pending()
    qtbot.waitUntil(lambda: any(e.state == CANDIDATE for e in w.state.session.entries.values()), timeout=60000)
    first_visible = time.perf_counter() - t0
    qtbot.waitUntil(held.is_set, timeout=60000)
    assert w.fills.busy
    shown = sum(e.state == CANDIDATE for e in w.state.session.entries.values())
    assert shown and w.undo_stack.count() > count
    try:
        with qtbot.waitSignal(w.fill_cancelled, timeout=60000):
            qtbot.mouseClick(w.fill_panel.cancel_btn, QtCore.Qt.LeftButton)
            # at once, before the engine has stopped
            assert w.fill_panel.progress.format() == "cancelling…" and not w.fill_panel.cancel_btn.isEnabled()
            assert "cancelling" in w.fill_panel.stage.text()
            released.set()
    finally:
        released.set()
    qtbot.waitUntil(lambda: not w.fills.busy, timeout=60000)
    assert _entries(w) == before  # exactly as it was: no candidate, decision or note left behind
    assert (w.undo_stack.count(), w.undo_stack.index()) == (count, index)
    assert not any(e.state != UNFILLED for e in w.state.session.entries.values() if e.decision is None)
    assert w.fill_panel.progress.format() == "idle" and "taken back" in w.statusBar().currentMessage()
    assert not w.table.model.refining
    record("gui_fill_pending", first_candidate_s=first_visible, cancel_to_idle_s=w.state.last_cancel_s, shown=shown)
