"""The demo end to end: quick start, a prior fill of the both-arms gap in the worker while the
event loop stays responsive, neighbour poses in the 3-D view, and the README screenshot."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time

import pytest
from PySide6 import QtCore

from gui_helpers import colour_pixels, save_shot
from mocapfill_gui.demo.files import ARM_GAP
from mocapfill_gui.gui.style import STATE_COLOURS
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE
from timings import record

pytestmark = pytest.mark.gui


class LoopLateness(QtCore.QObject):
    """Max lateness of a 10 ms QTimer: how long the GUI thread was unable to run events."""

    def __init__(self, interval_ms: int = 10):
        super().__init__()
        self.interval = interval_ms / 1000
        self.timer = QtCore.QTimer(self)
        self.timer.setTimerType(QtCore.Qt.PreciseTimer)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self._tick)
        self.worst = 0.0
        self.ticks = 0

    def start(self):
        self.last = time.perf_counter()
        self.timer.start()

    def stop(self):
        self.timer.stop()

    def _tick(self):
        now = time.perf_counter()
        self.worst = max(self.worst, now - self.last - self.interval)
        self.last = now
        self.ticks += 1


@pytest.mark.slow
def test_demo_opens_fast_and_its_prior_fill_shows_neighbours(qtbot, make_window, gui_env, artifacts):
    t0 = time.perf_counter()
    w = make_window()
    assert w.files.open_demo(), gui_env.messages
    qtbot.wait(10)
    startup = time.perf_counter() - t0
    assert "synthetic demo" in w.windowTitle()
    assert w.fill_panel.method.currentText() == "prior" and len(w.state.prior.paths) == 4

    arm = [g for g in w.state.session.gaps if w.state.session.labels[g.marker] in ARM_GAP[0]]
    assert w.state.selected in arm  # the window opens on the longest gap
    w.table.select_many(arm)
    assert sorted(w.review.target_gaps()) == sorted(arm)

    probe = LoopLateness()
    probe.start()
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        t1 = time.perf_counter()
        w.fill_flow.fill_selected()
        assert w.fill_panel.cancel_btn.isEnabled()
    fill_s = time.perf_counter() - t1
    probe.stop()
    assert all(w.state.session.state(g) == CANDIDATE for g in arm), done.args
    record("demo_window", startup_s=startup, prior_fill_s=fill_s, max_lateness_ms=probe.worst * 1000, ticks=probe.ticks)
    assert probe.ticks > fill_s * 5  # the loop kept running during the fill (a 10 ms timer: ~100 ticks a second)

    g = w.state.selected
    trace = w.state.session.entry(g).candidate.neighbours.posed()  # poses are made for the view
    assert trace is not None and trace.poses is not None
    w.playback.seek(g.start + g.frames // 2)
    qtbot.waitUntil(lambda: w.view3d.neighbour_count == min(trace.poses.shape[1], 8), timeout=10000)  # the heaviest
    img = w.view3d.grabFramebuffer()
    assert colour_pixels(img, STATE_COLOURS[CANDIDATE]) > 20, "candidate fills are not visible in the 3-D view"
    w.review.select_gap(g)
    w.review.accept_one()  # Shift+A: the decision is for that gap only
    assert (
        w.state.session.state(g) == ACCEPTED and sum(w.state.session.state(x) == CANDIDATE for x in arm) == len(arm) - 1
    )
    w.review.accept()  # A: the rest of the arm, which vanished with it, as one step
    assert all(w.state.session.state(x) == ACCEPTED for x in arm)
    assert w.undo_stack.undoText() == f"Accept {len(arm) - 1} gaps"
    w.review.select_gap(arm[-1])
    w.playback.seek(g.start + g.frames // 2)
    qtbot.wait(50)
    shot = save_shot(w, "main_window.png")
    assert shot.stat().st_size > 50_000


def test_a_newer_fill_request_cancels_the_older(qtbot, make_window, gui_env, monkeypatch):
    w = make_window()
    w.files.open_demo()
    g = w.state.selected
    with qtbot.waitSignal(w.fills.cancelled, timeout=30000) as cancelled, qtbot.waitSignal(w.fill_done, timeout=60000):
        first = w.fill_flow.request_fill([g])
        w.fill_panel.method.setCurrentText("linear")
        second = w.fill_flow.request_fill([g])
    assert cancelled.args[0] is first and second is not first
    assert w.state.session.entry(g).candidate.method == "linear"
    assert w.undo_stack.count() == 1  # only the newer result became a command


@pytest.mark.slow
def test_entry_point_opens_the_demo_quickly(gui_env):
    """``python -m mocapfill_gui --demo`` in a fresh process, with an empty demo cache."""
    env = dict(os.environ, MOCAPFILL_SMOKE_EXIT_MS="200")
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, "-m", "mocapfill_gui", "--demo"], capture_output=True, text=True, env=env, timeout=60
    )
    wall = time.perf_counter() - t0
    assert p.returncode == 0, p.stderr
    assert "synthetic demo" in p.stdout and "gaps: 15" in p.stdout, p.stdout + p.stderr
    record("entry_point", start_to_exit_s=wall)


@pytest.mark.slow
def test_build_a_prior_database_and_use_it(qtbot, make_window, gui_env, tmp_path):
    w = make_window()
    w.files.open_demo()
    sources = [p for p in w.state.prior.paths]
    out = tmp_path / "demo_db"
    with qtbot.waitSignal(w.prior_checked, timeout=60000) as checked:
        w.priors.build_prior(sources, str(out))
    assert checked.args == [True], gui_env.messages
    assert (out / "manifest.json").is_file() and w.state.prior.paths == [str(out)]
    assert gui_env.messages[-1][1] == "Prior database built" and "4 takes" in gui_env.messages[-1][2]
    w.review.select_gap(next(g for g in w.state.session.gaps if w.state.session.labels[g.marker] == "RFIN"))
    with qtbot.waitSignal(w.fill_done, timeout=60000) as done:
        w.fill_flow.fill_one()  # Shift+F: that gap alone, not the arm it vanished with
    [outcome] = done.args[0]
    assert outcome.method == "prior" and any("demo_prior" in s for s in outcome.neighbours.sources)


def test_playback_loops_over_the_selected_gap_with_a_margin(qtbot, make_window, gui_env):
    w = make_window()
    w.files.open_demo()
    g = min(w.state.session.gaps, key=lambda x: x.frames)
    w.review.select_gap(g)
    w.menu_actions.loop.setChecked(True)
    a, b = w.playback.loop
    assert a < g.start and b > g.stop and a >= 0
    frames = []
    w.playback.frame_changed.connect(frames.append)
    w.menu_actions.speed_box.setCurrentText("4x")
    w.table.view.setFocus()  # shortcuts work wherever the focus is
    qtbot.keyClick(w.table.view, QtCore.Qt.Key_Space)
    assert w.playback.playing
    # one loop takes well under a second at 4 x 120 fps; on a busy machine, as long as it takes
    qtbot.waitUntil(lambda: any(f2 < f1 for f1, f2 in itertools.pairwise(frames)), timeout=20000)
    qtbot.keyClick(w.table.view, QtCore.Qt.Key_Space)
    assert not w.playback.playing
    assert frames and all(a <= f < b for f in frames)
    assert any(f2 < f1 for f1, f2 in itertools.pairwise(frames)), "playback did not wrap around"
    assert w.timeline.playhead.value() == w.playback.frame
    before = w.playback.frame
    qtbot.keyClick(w, QtCore.Qt.Key_Right)
    assert (
        w.playback.frame == before + 1 and f"frame {w.state.take.frame_number(before + 1)} of" in w.status_frame.text()
    )


def test_cancel_button_stops_a_running_fill(qtbot, make_window, gui_env):
    w = make_window()
    w.files.open_demo()
    arm = [g for g in w.state.session.gaps if w.state.session.labels[g.marker] in ARM_GAP[0]]
    with qtbot.waitSignal(w.fills.cancelled, timeout=60000) as cancelled:
        req = w.fill_flow.request_fill(arm)
        assert w.fill_panel.cancel_btn.isEnabled()
        qtbot.mouseClick(w.fill_panel.cancel_btn, QtCore.Qt.LeftButton)
    assert cancelled.args[0] is req
    qtbot.waitUntil(lambda: not w.fill_panel.cancel_btn.isEnabled(), timeout=5000)
    assert all(w.state.session.state(g) == "unfilled" for g in arm) and w.undo_stack.count() == 0
    assert w.fill_panel.progress.format() == "idle"
