"""The review tools through the real window: the 3-D view (hover names a marker, a
click reviews its gap, trails, candidate and accepted colours with a legend, neighbour poses
overlaid or side by side, speed and acceleration under the curves) and candidates that say
what made them, load back into the panel, and keep the one a refill replaced (A/B)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui

from gui_helpers import colour_pixels, demo_filled, hover, painted_cells, pickable
from mocapfill_gui.gui.style import STATE_COLOURS
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE

pytestmark = pytest.mark.gui


@pytest.mark.slow
def test_3d_hover_click_trail_colours_and_legend(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env)
    v = w.view3d
    frame = w.playback.frame
    others = [g.marker for g in arm if g.marker != w.state.selected.marker and g.start <= frame < g.stop]
    m, pos = pickable(v, others)
    label = w.state.session.labels[m]

    hover(v, pos)  # hover: the marker's label, beside it and in the tooltip
    assert v.hover_text == label and v.toolTip() == label
    assert v.hover_label.text == label
    hover(v, QtCore.QPointF(2, 2))
    assert v.hover_text == "" and v.hover_label.text == ""

    qtbot.mouseClick(v, QtCore.Qt.LeftButton, pos=pos.toPoint())  # click: its gap at the playhead
    assert w.state.selected is not None and w.state.selected.marker == m
    assert w.state.selected.start <= frame < w.state.selected.stop
    assert w.curves.marker == m and v.selected_marker == m

    head = w.state.session.labels.index("LFHD")  # a marker with no gap here: its curves and a word why
    hpos = v.screen_position(head)
    if hpos is not None and v.marker_at(hpos.x(), hpos.y()) == head:
        qtbot.mouseClick(v, QtCore.Qt.LeftButton, pos=hpos.toPoint())
        assert w.curves.marker == head and "LFHD" in w.statusBar().currentMessage()
        assert "no gap" in w.statusBar().currentMessage()
        w.review.select_gap(next(g for g in arm if g.marker == m))

    # trail: the selected markers' paths through the gap, the fills in the candidate colour
    assert w.view3d_panel.trail.isChecked() and v.trail_segments > 0
    img = v.grabFramebuffer()
    candidate_px = colour_pixels(img, STATE_COLOURS[CANDIDATE])
    assert candidate_px > 40, "candidate fills (markers and trail) are not drawn in the candidate colour"
    assert colour_pixels(img, STATE_COLOURS[ACCEPTED]) < 10
    w.view3d_panel.trail.setChecked(False)
    assert v.trail_segments == 0
    w.view3d_panel.trail.setChecked(True)
    assert v.trail_segments > 0

    w.review.accept()  # the whole arm: accepted fills turn the accepted colour
    assert all(w.state.session.state(g) == ACCEPTED for g in arm)
    qtbot.wait(50)
    img = v.grabFramebuffer()
    assert colour_pixels(img, STATE_COLOURS[ACCEPTED]) > 40
    assert colour_pixels(img, STATE_COLOURS[CANDIDATE]) < candidate_px / 4

    legend = w.view3d_panel.legend
    assert legend.isVisible() and legend.width() == v.width()
    doc = QtGui.QTextDocument()
    doc.setHtml(legend.text())
    shown = doc.toPlainText().replace("\xa0", " ")
    for word in ("candidate", "accepted", "B: other candidate", "neighbours"):
        assert word in shown


@pytest.mark.slow
def test_neighbour_poses_overlaid_side_by_side_or_hidden_and_the_motion_strip(qtbot, make_window, gui_env):
    w, _ = demo_filled(qtbot, make_window, gui_env)
    v, panel = w.view3d, w.view3d_panel
    trace = w.state.session.entry(w.state.selected).candidate.neighbours.posed()
    k = trace.poses.shape[1]
    assert v.neighbour_mode == "overlay" and v.neighbour_count == min(k, 8)  # the heaviest overlaid

    w.menu_actions.neighbours["side"].trigger()  # View > Neighbour poses > Side by side (Ctrl+2)
    assert v.neighbour_mode == "side" and v.neighbour_count == 0
    qtbot.waitUntil(lambda: panel.grid.isVisible() and panel.grid.width() > 150, timeout=10000)
    painted_cells(panel.grid)  # paints: one cell per heaviest neighbour, heaviest first
    weights = [wt for _, wt in panel.grid.cells]
    assert len(weights) == min(k, 8) and weights == sorted(weights, reverse=True)
    assert panel.grid.total == k and all(" frame " in name for name, _ in panel.grid.cells)
    w.playback.step(1)  # the grid follows the playhead
    qtbot.waitUntil(lambda: len(painted_cells(panel.grid)) == min(k, 8), timeout=10000)

    w.menu_actions.neighbours["off"].trigger()
    assert v.neighbour_count == 0 and not panel.grid.isVisible()
    assert panel.mode.currentData() == "off"
    panel.mode.setCurrentIndex(0)  # the box in the view's bar does the same, and the menu follows
    assert v.neighbour_mode == "overlay" and v.neighbour_count == min(k, 8)  # the heaviest overlaid
    assert w.menu_actions.neighbours["overlay"].isChecked()

    # speed and acceleration under x/y/z: the whole track, the fill in the candidate colour
    g = w.state.selected
    strip = w.curves.motion
    assert len(strip.plots) == 2 and all(p.isVisible() for p in strip.plots)
    for i in range(2):
        x, y = strip.cands[i].getData()
        inside = (x >= g.start) & (x < g.stop)
        assert inside.sum() >= g.frames - 2 and np.isfinite(y[inside]).all()
        _, data = strip.data[i].getData()
        assert np.isfinite(data).sum() > 0.5 * len(data)
    x, speed = strip.cands[0].getData()
    assert np.nanmax(speed) < 20.0  # m/s: a hand, not a unit mix-up


def _fill_prior_k(qtbot, w, k: int, skeleton: float = 10.0) -> None:
    w.fill_panel.method.setCurrentText("prior")
    w.fill_panel.k.setValue(k)
    w.fill_panel.w_skeleton.set_value(skeleton)
    with qtbot.waitSignal(w.fill_done, timeout=120000):
        w.fill_flow.fill_one()


def _settings_cell(w, gap) -> str:
    m = w.table.model
    row = m.gaps.index(gap)
    return m.data(m.index(row, COLUMNS.index("Settings")))


@pytest.mark.slow
def test_candidates_say_what_made_them_load_back_and_keep_b(qtbot, make_window, gui_env, cut_take):
    """What made a candidate is shown and loads back; a refill keeps the one it replaced (A/B)."""
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    w.priors.set_prior(None, check=False)  # the take's own frames: no other file needed
    g = next(x for x in w.state.session.gaps if w.state.session.labels[x.marker] == "LELB")
    w.review.select_gap(g, whole_group=False)
    _fill_prior_k(qtbot, w, 8, skeleton=3.0)
    box = w.candidate_box
    assert "k 8 · w 1/30/1000/3" in box.a.text() and "B: none yet" in box.b.text()
    assert _settings_cell(w, g) == "k 8 · 1/30/1000/3"  # all four weights

    _fill_prior_k(qtbot, w, 32)  # a refill keeps the first candidate as B
    e = w.state.session.entry(g)
    assert e.previous is not None and "k 32" in box.a.text() and "k 8" in box.b.text()
    assert _settings_cell(w, g).startswith("⇄ k 32")
    assert w.curves.other.shown == 1  # B drawn dashed on the curves
    assert g.marker in w.view3d.others  # and as a trail in 3-D

    w.menu_actions.undo.trigger()  # Ctrl+Z restores the k = 8 candidate: the box says so, not the panel
    assert w.state.session.entry(g).request.k == 8
    assert "k 8" in box.a.text() and w.fill_panel.k.value() == 32
    assert box.diff.isVisible() and "k 32 (candidate: 8)" in box.diff.text()
    assert "skeleton 10 (candidate: 3)" in box.diff.text()
    box.load_a.click()  # the panel takes the candidate's settings back
    assert w.fill_panel.k.value() == 8 and w.fill_panel.method.currentText() == "prior"
    assert w.fill_panel.w_skeleton.value() == pytest.approx(3.0)
    assert box.diff.text() == ""  # the line stays (empty): nothing under the box moves

    w.menu_actions.redo.trigger()
    assert w.state.session.entry(g).request.k == 32
    accept_b = next(a for a in w.actions() if a.shortcut().toString() == "B")
    accept_b.trigger()  # B: the other candidate is the one under review
    e = w.state.session.entry(g)
    assert e.request.k == 8 and e.previous_request.k == 32
    assert "Switch" in w.undo_stack.undoText()
    w.review.accept_one()  # one of the two is accepted: the one under review
    assert w.state.session.state(g) == ACCEPTED and w.state.session.entry(g).request.k == 8
    assert np.array_equal(
        w.state.session.accepted_fills()[g], w.state.session.entry(g).candidate.values
    )  # what export writes
    w.menu_actions.undo.trigger()
    w.menu_actions.undo.trigger()  # the switch undone as well
    assert w.state.session.entry(g).request.k == 32

    # both candidates and what made them come back with the take
    w.close()
    w2 = make_window()
    assert w2.files.open_take(cut_take), gui_env.messages
    e2 = w2.state.session.entry(g)
    assert e2.request.k == 32 and e2.previous_request.k == 8
    assert _settings_cell(w2, g).startswith("⇄ k 32")
    w2.review.select_gap(g, whole_group=False)
    assert "k 32" in w2.candidate_box.a.text() and "k 8" in w2.candidate_box.b.text()
    w2.candidate_box.load_b.click()
    assert w2.fill_panel.k.value() == 8 and w2.fill_panel.w_skeleton.value() == pytest.approx(3.0)
