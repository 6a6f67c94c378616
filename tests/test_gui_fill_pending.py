"""Fill all pending through the real window: classic candidates show while the prior is still
busy, a method that fails says so, only gaps without a candidate are filled, F asks before
it turns accepted fills back into candidates, and gaps longer than the Fill dock's limit are
left alone."""

from __future__ import annotations

import threading
from dataclasses import replace

import pytest
from PySide6 import QtCore

from gui_helpers import fill
from helpers import write_with_gaps
from mocapfill_gui.engine.auto import registered
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, UNFILLED

pytestmark = pytest.mark.gui
# single markers and small groups spread over 01_01 (2751 frames): enough gaps (>= 20) for auto
# to share its classic work with the helper process, in three batches of groups
CUTS = [(m, 150 + 60 * m, 150 + 60 * m + 30 + 3 * m) for m in range(36)]
GROUP = [(m, 2450, 2520) for m in (36, 37, 38, 39)]  # four markers vanishing together


@pytest.fixture
def cut_take(shared_take, tmp_path):
    real = shared_take("01_01.c3d")
    folder = tmp_path / "takes"
    folder.mkdir()
    return write_with_gaps(real, CUTS + GROUP, folder / "01_01_cut.c3d")


@pytest.fixture
def held_prior(monkeypatch):
    """The prior, held as it starts on the real gaps until ``released`` is set: whatever the
    machine's speed, the test sees what the window shows while the prior is busy."""
    cands = registered.candidates()
    real = cands["prior"]
    started, released = threading.Event(), threading.Event()

    def run(ctx, gaps, options, progress, cancel, *args, **kwargs):
        if not options.values_only:  # the real gaps, not a test round
            started.set()
            released.wait(120)
        return real.run(ctx, gaps, options, progress, cancel, *args, **kwargs)

    monkeypatch.setitem(cands, "prior", replace(real, run=run))
    yield started, released
    released.set()


def test_classic_candidates_show_while_the_prior_runs_and_its_failure_is_said(
    qtbot, make_window, gui_env, cut_take, vendor_path, held_prior
):
    started, released = held_prior
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    # a prior of another marker set: it fails on this take (it shares none of its markers)
    w.priors.set_prior([str(vendor_path("Vicon.c3d"))], check=False)
    w.fill_panel.method.setCurrentText("auto")
    gaps = list(w.state.session.gaps)
    assert len(gaps) >= 30
    said: list[str] = []  # the status line's messages (the take's check may speak after the fill)
    w.statusBar().messageChanged.connect(said.append)
    w.fill_flow.fill_pending()
    qtbot.waitUntil(started.is_set, timeout=60000)
    at_start = w.fill_panel.progress.value()
    try:
        # every cut gap has its classic candidate while the prior is still held (held, the whole
        # fill used to show the first batch's two groups only)
        cut = [g for g in gaps if (g.marker, g.start, g.stop) in CUTS]
        assert len(cut) >= 30
        qtbot.waitUntil(lambda: all(w.state.session.state(g) == CANDIDATE for g in cut), timeout=120000)
        assert w.fills.busy and not released.is_set()
        qtbot.waitUntil(lambda: w.fill_panel.progress.value() > at_start, timeout=10000)  # the bar moved meanwhile
    finally:
        released.set()
    with qtbot.waitSignal(w.fill_done, timeout=120000):
        pass
    assert any(m.startswith("prior failed:") and "goes on with the other methods" in m for m in said), said
    assert any(m.startswith("auto: filled") and "prior failed:" in m and "shares" in m for m in said), said
    basis = w.state.session.entry(cut[0]).candidate.quality_basis
    assert "prior failed:" in basis, basis  # the gap's reason says it too


def test_fill_all_pending_fills_only_gaps_without_a_candidate_and_f_asks_before_undoing_accepts(
    qtbot, make_window, gui_env, cut_take
):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    s = w.state.session
    group = [g for g in s.gaps if (g.marker, g.start, g.stop) in GROUP]
    assert len(group) == 4
    w.review.select_gap(group[0])
    fill(qtbot, w, "spline")
    mine = {g: s.entry(g).candidate for g in group}
    assert all(c is not None for c in mine.values())

    w.fill_panel.method.setCurrentText("linear")
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        qtbot.mouseClick(w.fill_panel.fill_all_btn, QtCore.Qt.LeftButton)
    asked = {o.gap for o in done.args[0]}
    assert asked and not asked & set(group)  # the group's candidates were not filled again
    assert all(s.entry(g).candidate is mine[g] and s.entry(g).candidate.method == "spline" for g in group)
    assert all(s.state(g) != UNFILLED for g in asked if s.entry(g).candidate is not None)
    # again: only what is still without a candidate (01_01's own gaps that no method can fill)
    left = {g for g in s.pending() if s.entry(g).candidate is None}
    assert left and len(left) < len(asked)
    count = w.undo_stack.count()
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        qtbot.mouseClick(w.fill_panel.fill_all_btn, QtCore.Qt.LeftButton)
    assert {o.gap for o in done.args[0]} == left and w.undo_stack.count() == count

    # F on an accepted group asks first, naming how many accepted fills would go back
    w.review.select_gap(group[0])
    qtbot.keyClick(w, QtCore.Qt.Key_A)
    assert all(s.state(g) == ACCEPTED for g in group)
    gui_env.answer = False
    qtbot.keyClick(w, QtCore.Qt.Key_F)
    assert gui_env.questions and "4 accepted fills would return to candidates" in gui_env.questions[-1][1]
    assert not w.fills.busy and all(s.state(g) == ACCEPTED for g in group)  # declined: nothing changed
    gui_env.answer = True
    with qtbot.waitSignal(w.fill_done, timeout=60000):
        qtbot.keyClick(w, QtCore.Qt.Key_F)
    assert all(s.state(g) == CANDIDATE and s.entry(g).candidate.method == "linear" for g in group)
    assert len(gui_env.questions) == 2

    # Fill all again: waiting candidates are refilled on purpose, the one they had kept as B
    before = {g: s.entry(g).candidate for g in s.pending() if s.entry(g).candidate is not None}
    w.fill_panel.method.setCurrentText("spline")
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        w.fill_flow.fill_all_again()
    again = {o.gap for o in done.args[0]}
    assert set(before) <= again
    refilled = [g for g in before if s.entry(g).candidate is not before[g]]
    assert refilled and all(s.entry(g).previous is before[g] for g in refilled)
    assert len(gui_env.questions) == 2  # nothing accepted among them: no question


def test_fill_gaps_up_to_n_frames_leaves_longer_gaps_alone_and_is_remembered(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    s = w.state.session
    said: list[str] = []  # the status line's messages (the take's check may speak after the fill)
    w.statusBar().messageChanged.connect(said.append)
    spin = w.fill_panel.max_gap
    assert spin.value() == 0 and spin.text() == "any length"
    spin.selectAll()
    qtbot.keyClicks(spin.lineEdit(), "60")
    assert w.fill_panel.max_gap_frames() == 60
    w.fill_panel.method.setCurrentText("linear")
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        qtbot.mouseClick(w.fill_panel.fill_all_btn, QtCore.Qt.LeftButton)
    asked = {o.gap for o in done.args[0]}
    short = {g for g in s.gaps if g.frames <= 60}
    assert asked == short and any(s.state(g) == CANDIDATE for g in short)
    longer = [g for g in s.gaps if g.frames > 60]
    assert longer and all(s.state(g) == UNFILLED and not s.entry(g).note for g in longer)
    assert any(f"{len(longer)} gaps longer than 60 frames left alone" in m for m in said)
    # F fills what is selected, however long
    w.review.select_gap(longer[0])
    with qtbot.waitSignal(w.fill_done, timeout=60000):
        qtbot.keyClick(w, QtCore.Qt.Key_F)
    assert s.state(longer[0]) == CANDIDATE
    w.close()
    again = make_window()
    assert again.fill_panel.max_gap.value() == 60  # remembered in the settings
