"""The 3-D view as the place to judge a fill, through the real window: the review layout gives
the 3-D view and the curves half the window and keeps the technician's sizes per screen size,
"frame the gap" brings the group under review close, a fill is drawn with its bones (sticks in
its state's colour, red where a bone is off its length, and a strip of the worst bone over
time), one trail by default, at most eight neighbour poses overlaid, and side-by-side tiles
that say take, frame and weight while the main view keeps more than half the room."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from PySide6 import QtCore

from gui_helpers import colour_pixels, demo_filled, fill, painted_cells
from mocapfill_gui.core.skeleton import length_deviation
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.style import BONE_BAD, STATE_COLOURS
from mocapfill_gui.gui.view3d.panel import SIDE_VIEW_SHARE
from mocapfill_gui.gui.window.layout import WindowLayout
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, SetCandidates

pytestmark = [pytest.mark.gui, pytest.mark.slow]


def stage_share(w) -> float:
    """The 3-D view's and the curves' part of the window's area."""
    v, c = w.view3d_panel, w.curves
    return (v.width() * v.height() + c.width() * c.height()) / (w.width() * w.height())


def settled(qtbot, w) -> None:
    """The layout after the window's deferred fits (they run once the docks have their sizes)."""
    qtbot.waitUntil(lambda: w.state.session is not None and w.timeline.height() < 0.3 * w.height(), timeout=10000)
    qtbot.wait(50)


def test_the_stage_takes_half_the_window_and_the_sizes_are_kept_per_screen_size(
    qtbot, make_window, gui_env, monkeypatch
):
    w = make_window((1600, 1000))
    assert w.files.open_demo(), gui_env.messages
    settled(qtbot, w)
    assert stage_share(w) >= 0.5, f"3-D view and curves: {stage_share(w):.2f} of the window"
    assert w.view3d.width() >= 500 and w.view3d.height() >= 600  # was 415 x 290

    # the technician gives the timeline more room and the 3-D view more width, and narrows the docks
    total = sum(w.split.sizes())
    w.split.setSizes([330, total - 330])
    w.split.splitterMoved.emit(330, 1)  # as the handle's drag does
    bottom = sum(w.bottom.sizes())
    w.bottom.setSizes([int(0.62 * bottom), bottom - int(0.62 * bottom)])
    w.bottom.splitterMoved.emit(int(0.62 * bottom), 1)
    w.resizeDocks([w.table_dock], [440], QtCore.Qt.Orientation.Horizontal)
    qtbot.wait(100)
    mine = (w.split.sizes()[0], w.bottom.sizes()[0], w.table_dock.width())
    w.close()

    again = make_window((1600, 1000))  # the next start on this screen: the same layout
    assert again.files.open_demo(), gui_env.messages
    qtbot.wait(200)
    back = (again.split.sizes()[0], again.bottom.sizes()[0], again.table_dock.width())
    assert all(abs(a - b) <= 4 for a, b in zip(back, mine)), (back, mine)
    again.close()

    # a screen of another size has its own layout: the review layout, not the one set above
    monkeypatch.setattr(WindowLayout, "screen_key", lambda self: "1920x1080")
    other = make_window((1600, 1000))
    assert other.files.open_demo(), gui_env.messages
    settled(qtbot, other)
    assert abs(other.split.sizes()[0] - 330) > 60 and stage_share(other) >= 0.5


def test_a_fill_is_drawn_with_its_bones_in_its_state_colour(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env, size=(1600, 1000))
    v, s = w.view3d, w.state.session
    arm_markers = {g.marker for g in arm}
    drawn = [tuple(v.sticks[i]) for i in v.figure.filled_sticks]
    assert drawn and all(a in arm_markers or b in arm_markers for a, b in drawn)
    ends = {m for pair in drawn for m in pair}
    assert arm_markers <= ends  # every filled marker has its sticks, not only a dot
    assert len(v.figure.filled) == 2 * len(drawn)  # one segment per stick through the fill
    v.set_trail(None)  # what is counted below is the sticks and the dots, not the trail
    img = v.grab_image()
    candidate_px = colour_pixels(img, STATE_COLOURS[CANDIDATE])
    assert candidate_px > 300, "the filled arm's sticks are not drawn in the candidate colour"

    w.review.select_gap(arm[0])
    w.review.accept()  # the whole arm: its sticks turn the accepted colour
    assert all(s.state(g) == ACCEPTED for g in arm)
    qtbot.wait(50)
    v.set_trail(None)
    img = v.grab_image()
    assert colour_pixels(img, STATE_COLOURS[ACCEPTED]) > 300
    assert colour_pixels(img, STATE_COLOURS[CANDIDATE]) < candidate_px / 4


def _forearm_too_long(w, gap, factor: float = 1.25):
    """The gap's candidate with the elbow moved away from the forearm marker: ELB-FRM is
    ``factor`` times as long as the fill made it (the forearm grew)."""
    s, take = w.state.session, w.state.take
    c = s.entry(gap).candidate
    frm = take.positions[gap.start : gap.stop, take.canonical.index("LFRM")]
    return replace(c, values=frm + factor * (c.values - frm))


def test_a_stick_off_its_median_length_is_red_and_the_bone_strip_shows_it(
    qtbot, make_window, gui_env, cut_take, monkeypatch
):
    w = make_window((1600, 1000))
    assert w.files.open_take(cut_take), gui_env.messages
    s, v = w.state.session, w.view3d
    elbow = s.labels.index(next(lab for lab in s.labels if lab.endswith("LELB")))
    gap = next(g for g in s.gaps if g.marker == elbow)
    w.review.select_gap(gap)
    fill(qtbot, w, "rigid")  # the elbow carried with the arm: its bones keep their length
    mid = gap.start + gap.frames // 2
    w.playback.seek(mid)
    qtbot.wait(50)
    filled = v.figure.filled_sticks
    assert filled and all(elbow in v.sticks[i] for i in filled)  # the elbow's sticks, drawn through the fill
    dev = length_deviation(v.positions[mid][None] * v.scale, v.sticks[filled], v.bone_medians[filled])[0]
    assert v.figure.red == [i for i, d in zip(filled, dev) if d > 0.1] == []  # within 10 %: no red
    assert not colour_pixels(v.grab_image(), BONE_BAD, tol=30)

    # a fill with the forearm 25 % too long: the elbow-forearm stick is red, in 3-D and on the strip
    bad = _forearm_too_long(w, gap)
    assert w.review.push(lambda: SetCandidates(s, [bad], text="a wrong fill"))
    w.playback.seek(mid)
    qtbot.wait(50)
    frm = s.labels.index(next(lab for lab in s.labels if lab.endswith("LFRM")))
    red = [tuple(sorted(v.sticks[i])) for i in v.figure.red]
    assert tuple(sorted((elbow, frm))) in red
    assert colour_pixels(v.grab_image(), BONE_BAD, tol=30) > 30, "the stretched forearm is not drawn red"
    strip = w.curves.bones
    assert strip.markers and elbow in strip.markers
    inside = strip.worst[gap.start : gap.stop]
    outside = np.r_[strip.worst[: gap.start - 30], strip.worst[gap.stop + 30 :]]
    assert np.nanmax(inside) > 0.2 > np.nanmedian(outside)  # the fill's stretch stands out in time
    assert abs(strip.limit.value() - 10.0) < 1e-9  # the tolerance line, in per cent

    # the tolerance is the studio's: at 60 % the same stick is not red any more, and it is kept
    def set_60(dlg):
        dlg.percent.setValue(60.0)
        return True

    monkeypatch.setattr(dialogs, "run_dialog", set_60)
    assert w.tools.edit_bone_tolerance()
    assert v.figure.red == [] and abs(strip.limit.value() - 60.0) < 1e-9
    w.close()
    later = make_window((1600, 1000))
    assert abs(later.view3d.bone_tolerance - 0.6) < 1e-9


def test_frame_the_gap_centres_and_zooms_on_the_group(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env, size=(1600, 1000))
    v = w.view3d

    def spread() -> float:
        pts = [v.screen_position(g.marker) for g in arm]
        xy = np.array([(p.x(), p.y()) for p in pts if p is not None])
        inside = ((xy >= 0) & (xy <= [v.width(), v.height()])).all()
        return float(np.ptp(xy, axis=0).max()) / min(v.width(), v.height()) if inside else 0.0

    before = spread()
    w.menu_actions.follow.setChecked(True)
    qtbot.keyClick(w, QtCore.Qt.Key_G)  # View > Frame the gap
    qtbot.wait(50)
    assert v.focus and set(v.focus) == {g.marker for g in arm}
    assert spread() > max(0.35, 1.5 * before), (before, spread())
    centre = np.array([v.opts["center"].x(), v.opts["center"].y(), v.opts["center"].z()])
    group = v.positions[v.frame, [g.marker for g in arm]] * v.scale
    assert np.linalg.norm(centre - np.nanmean(group, axis=0)) < 50.0  # mm: on the group
    w.playback.step(5)  # following, the framed group stays in the middle
    qtbot.wait(50)
    group = v.positions[v.frame, [g.marker for g in arm]] * v.scale
    centre = np.array([v.opts["center"].x(), v.opts["center"].y(), v.opts["center"].z()])
    assert np.linalg.norm(centre - np.nanmean(group, axis=0)) < 1.0


def test_one_trail_by_default_every_one_with_shift_and_eight_neighbours_at_most(qtbot, make_window, gui_env, capfd):
    w, arm = demo_filled(qtbot, make_window, gui_env, size=(1600, 1000))
    v, panel = w.view3d, w.view3d_panel
    assert len(v.group_markers()) == len(arm) and v.trail_markers() == [w.state.selected.marker]
    one = v.trail_segments
    assert one > 0
    qtbot.mouseClick(panel.trail, QtCore.Qt.LeftButton, QtCore.Qt.ShiftModifier)  # Shift+click: all of them
    assert panel.trail.all and panel.trail.isChecked() and panel.trail.text() == "trails: all"
    assert len(v.trail_markers()) == len(arm) and v.trail_segments > 5 * one
    qtbot.mouseClick(panel.trail, QtCore.Qt.LeftButton, QtCore.Qt.ShiftModifier)
    assert not panel.trail.all and v.trail_segments == one
    capfd.readouterr()
    qtbot.mouseClick(panel.trail, QtCore.Qt.LeftButton)  # a plain click still turns it off
    assert not panel.trail.isChecked() and v.trail_segments == 0
    v.grabFramebuffer()  # the trail emptied before the next paint draws without an error
    assert "Error while drawing" not in "".join(capfd.readouterr())  # pyqtgraph prints and goes on

    k = w.view3d.trace.poses.shape[1]  # the gap on screen: its poses made for the view
    assert k > 8 and v.neighbour_mode == "overlay" and v.neighbour_count == 8  # the heaviest, not all 32

    w.menu_actions.neighbours["side"].trigger()
    qtbot.waitUntil(lambda: bool(painted_cells(panel.grid)), timeout=10000)
    sizes = panel.split.sizes()
    assert sizes[0] >= 0.5 * sum(sizes) and abs(sizes[0] / sum(sizes) - SIDE_VIEW_SHARE) < 0.02
    assert len(panel.grid.titles) == len(panel.grid.cells) == 8
    for (name, weight), (first, *rest) in zip(panel.grid.cells, panel.grid.titles):
        take, _, frame = name.rpartition(" frame ")
        assert first.endswith((take, "…"))  # "1. demo_prior_02" (elided only if a cell is narrow)
        # the frame and the weight whole, on a line of their own (or one each in narrow cells)
        assert " · ".join(rest) == f"frame {frame} · w {weight:.2f}", rest
