"""The timeline draws batched shapes: fast with 100 markers x 100,000 frames, exact hit-testing."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PySide6 import QtCore

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.gui.timeline.gap_timeline import GapTimeline
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, UNFILLED, Decide, History, ReviewSession, SetCandidates
from timings import record

pytestmark = pytest.mark.gui
M, F = 100, 100_000

LINEAR = MethodRef.of("linear", Family.CLASSIC)


def synthetic_gaps(per_marker: int = 200, seed: int = 0) -> list[Gap]:
    rng = np.random.default_rng(seed)
    gaps = []
    for m in range(M):
        starts = np.sort(rng.choice(np.arange(0, F - 400, 400), per_marker, replace=False))
        lengths = rng.integers(1, 300, per_marker)
        gaps += [Gap(m, int(a), int(a + n)) for a, n in zip(starts, lengths)]
    return gaps


@pytest.fixture
def big(qtbot):
    gaps = synthetic_gaps()
    session = ReviewSession("/synthetic.c3d", "0" * 64, gaps, [f"M{i:03d}" for i in range(M)], F, 120.0)
    tl = GapTimeline()
    qtbot.addWidget(tl)
    tl.resize(1400, 700)
    tl.show()
    qtbot.waitExposed(tl)
    return session, tl


def test_timeline_with_100_markers_and_100k_frames(big, artifacts):
    session, tl = big
    t0 = time.perf_counter()
    tl.set_session(session, session.labels, F, 120.0)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    tl.grab()  # a full paint of every gap shape
    paint = time.perf_counter() - t0
    drawn = tl.drawn_gaps()
    assert sorted(drawn[UNFILLED]) == sorted(session.gaps) and tl.path_counts()[UNFILLED] == len(session.gaps)

    h = History(session)
    some = session.gaps[::7]
    h.push(SetCandidates(session, [GapFill(g, np.zeros((g.frames, 3)), LINEAR) for g in some]))
    h.push(Decide(session, some[::2], ACCEPTED))
    t0 = time.perf_counter()
    tl.update_gaps(some)
    update = time.perf_counter() - t0
    t0 = time.perf_counter()
    tl.grab()
    repaint = time.perf_counter() - t0
    counts = tl.path_counts()
    assert counts[ACCEPTED] == len(some[::2]) and counts[CANDIDATE] == len(some) - len(some[::2])
    assert sum(counts.values()) == len(session.gaps)
    numbers = {
        "gaps": len(session.gaps),
        "markers": M,
        "frames": F,
        "build_s": build,
        "first_paint_s": paint,
        "update_s": update,
        "repaint_s": repaint,
    }
    record("timeline", **numbers)


def test_hit_testing_and_hover_name_the_gap(big, qtbot):
    session, tl = big
    tl.set_session(session, session.labels, F, 120.0)
    vb = tl.getPlotItem().getViewBox()
    g = session.gaps[5 * 200 + 17]
    vb.setRange(xRange=(g.start - 500, g.stop + 500), yRange=(g.marker - 5, g.marker + 5), padding=0)
    qtbot.waitUntil(lambda: tl.gap_at((g.start + g.stop) / 2, g.marker) == g, timeout=10000)
    assert tl.gap_at((g.start + g.stop) / 2, g.marker + 1) != g
    assert tl.gap_at(g.stop + 200, g.marker) is None or tl.gap_at(g.stop + 200, g.marker).start > g.stop
    scene = vb.mapViewToScene(QtCore.QPointF((g.start + g.stop) / 2, g.marker))
    tl._moved(scene)
    assert f"M{g.marker:03d}" in tl.hover_text and f"{g.frames} frames" in tl.hover_text
    assert f"{g.start / 120:.2f}" in tl.hover_text
    with qtbot.waitSignal(tl.gap_clicked) as clicked:
        qtbot.mouseClick(tl.viewport(), QtCore.Qt.LeftButton, pos=tl.mapFromScene(scene))
    assert clicked.args[0] == g
    # a click beside any gap moves the playhead
    with qtbot.waitSignal(tl.seek_requested) as seek:
        free = vb.mapViewToScene(QtCore.QPointF(g.start - 450, g.marker + 0.5))
        qtbot.mouseClick(tl.viewport(), QtCore.Qt.LeftButton, pos=tl.mapFromScene(free))
    assert abs(seek.args[0] - (g.start - 450)) <= 2


def _wheel(widget, pos, delta, mods=QtCore.Qt.NoModifier):
    from PySide6 import QtGui, QtWidgets

    p = QtCore.QPointF(pos)
    ev = QtGui.QWheelEvent(
        p,
        QtCore.QPointF(widget.mapToGlobal(pos)),
        QtCore.QPoint(0, 0),
        QtCore.QPoint(0, delta),
        QtCore.Qt.NoButton,
        mods,
        QtCore.Qt.NoScrollPhase,
        False,
    )
    QtWidgets.QApplication.sendEvent(widget.viewport(), ev)


def test_wheel_zooms_time_and_shift_wheel_scrolls_rows(big, qtbot):
    session, tl = big
    tl.set_session(session, session.labels, F, 120.0)
    vb = tl.getPlotItem().getViewBox()
    vb.setRange(xRange=(0, 50_000), yRange=(0, 20), padding=0)
    qtbot.waitUntil(
        lambda: abs(vb.viewRange()[0][1] - 50_000) < 1 and abs(vb.viewRange()[1][1] - 20) < 0.01, timeout=10000
    )
    centre = tl.mapFromScene(vb.mapViewToScene(QtCore.QPointF(25_000, 10)))
    (x0, x1), (y0, y1) = vb.viewRange()
    _wheel(tl, centre, 120)
    (a0, a1), (b0, b1) = vb.viewRange()
    assert (a1 - a0) < 0.9 * (x1 - x0) and (b0, b1) == (y0, y1)
    _wheel(tl, centre, -120, QtCore.Qt.ShiftModifier)
    (c0, c1), (d0, d1) = vb.viewRange()
    assert (c0, c1) == (a0, a1) and d0 > b0 and abs((d1 - d0) - (b1 - b0)) < 1e-6
