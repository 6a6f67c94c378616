"""Run by tests/test_gui_long_fill.py in a pytest process of its own (a worker that ran other
tests first still holds their memory). A take of 100,000 frames filled in the real window: the
neighbour poses behind the prior's fills are made for the gap on screen only (16 KB per filled
frame when every fill kept them), so the window stays under 2 GB while it fills and after, and
shows the same poses for the frame under the playhead."""

from __future__ import annotations

import multiprocessing
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import psutil
import pytest
from PySide6 import QtCore

from helpers import write_points
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, GapFill
from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only
from timings import record

pytestmark = pytest.mark.gui
FRAMES = 100_000
LIMIT = 2 * 2**30


def _write_long_take(source: Path, out: Path) -> None:
    """01_01's labelled markers repeated to 100,000 frames, with 0.5 % of the samples cut
    (scattered, 0.3 s on average)."""
    ctx = labelled_only(FillContext.from_take(load_take(source)))
    pos = np.tile(ctx.positions, (-(-FRAMES // ctx.n_frames), 1, 1))[:FRAMES]
    cut = cut_scattered(replace(ctx, positions=pos), 0.005, 0.3, np.random.default_rng(5))
    write_points(out, cut.ctx.positions, list(ctx.labels), ctx.rate)


@pytest.fixture
def long_take(take_path, tmp_path):
    """The long take, written by a process of its own: the C3D writer's heap (900 MB for this
    take, kept by the allocator after it is freed) would otherwise count as the window's."""
    out = tmp_path / "long.c3d"
    child = multiprocessing.get_context("spawn").Process(target=_write_long_take, args=(take_path("01_01.c3d"), out))
    child.start()
    child.join()
    assert child.exitcode == 0 and out.exists()
    return out


class _Peak:
    """The process's resident memory, sampled while the fill runs."""

    def __init__(self) -> None:
        self.proc, self.peak, self.stop = psutil.Process(), 0, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self.stop.wait(0.05):
            self.peak = max(self.peak, self.proc.memory_info().rss)

    def __enter__(self) -> _Peak:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join()
        self.peak = max(self.peak, self.proc.memory_info().rss)


def test_a_100k_frame_take_filled_in_the_window_holds_no_poses_and_stays_under_2_gb(
    qtbot, make_window, gui_env, long_take
):
    w = make_window()
    assert w.files.open_take(long_take), gui_env.messages
    s = w.state.session
    assert s.n_frames == FRAMES and len(s.gaps) > 300
    w.fill_panel.method.setCurrentText("prior")  # the take's own frames as prior
    opened = psutil.Process().memory_info().rss
    t0 = time.perf_counter()
    with _Peak() as peak:
        with qtbot.waitSignal(w.fill_done, timeout=900000) as done:
            qtbot.mouseClick(w.fill_panel.fill_all_btn, QtCore.Qt.LeftButton)
        qtbot.waitUntil(lambda: w.workers.running == 0, timeout=120000)  # the autosave's writes too
    fill_s = time.perf_counter() - t0
    fills = [o for o in done.args[0] if isinstance(o, GapFill)]
    assert len(fills) > 0.9 * len(s.gaps)
    # no fill holds its poses: each trace can make them (same key as the autosave's block)
    held = [c for c in (s.entry(g).candidate for g in s.gaps) if c is not None and c.neighbours is not None]
    assert len(held) == len(fills) and all(c.neighbours.poses is None and c.neighbours.block_key for c in held)
    rss = psutil.Process().memory_info().rss
    spans: dict[str, tuple[int, int]] = {}  # each solve's frames: what its block of poses would hold
    for c in held:
        t = c.neighbours
        a, b = spans.get(t.block_key, (t.start, t.start))
        spans[t.block_key] = (min(a, t.start), max(b, t.start + len(t.weight)))
    k = held[0].neighbours.weight.shape[1]
    if_held = sum(b - a for a, b in spans.values()) * k * len(s.labels) * 3 * 4
    # the window stays under 2 GB while the prior fills from the take's own frames and after
    assert peak.peak < LIMIT and rss < LIMIT, (peak.peak / 2**30, rss / 2**30)

    # the gap under review: its poses made for the view, the same as the fill's own
    g = max((o.gap for o in fills), key=lambda g: g.frames)
    w.review.select_gap(g)
    w.playback.seek(g.start + g.frames // 2)
    qtbot.waitUntil(lambda: w.view3d.neighbour_count > 0, timeout=10000)
    trace = s.entry(g).candidate.neighbours
    row = g.frames // 2 + g.start - trace.start
    shown, _weight, _names = w.view3d.neighbour_poses()
    np.testing.assert_allclose(shown, trace.posed().poses[row].astype(np.float64) * w.view3d.scale, equal_nan=True)
    record(
        "gui_long_fill",
        frames=FRAMES,
        gaps=len(s.gaps),
        fill_s=fill_s,
        rss_open_mb=opened / 2**20,
        peak_rss_mb=peak.peak / 2**20,
        rss_after_mb=rss / 2**20,
        poses_if_held_mb=if_held / 2**20,
    )
