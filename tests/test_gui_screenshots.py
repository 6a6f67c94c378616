"""The review window at 1600 x 1000 and 1024 x 700, for docs/gui.md.

MOCAPFILL_UPDATE_SCREENSHOTS=1 writes them to docs/screenshots; otherwise to tests/artifacts.
Each shot is also checked for what made the old layout hard to use: a gap table of a few rows,
dock titles cut, an empty band under the fill panel.
"""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from gui_helpers import check_usable, demo_filled, hover, no_empty_band, painted_cells, pickable, save_shot
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE

pytestmark = [pytest.mark.gui, pytest.mark.slow]
SIZES = [(1600, 1000), (1024, 700)]


def _name(what: str, size) -> str:
    return f"{what}_{size[0]}x{size[1]}.png"


@pytest.mark.parametrize("size", SIZES)
def test_review_screenshots(qtbot, make_window, gui_env, size):
    w, arm = demo_filled(qtbot, make_window, gui_env, size=size)
    g = w.state.selected
    # a refill of the gap under review with another k: A and B to compare
    w.review.select_gap(g, whole_group=False)
    w.fill_panel.k.setValue(4)
    with qtbot.waitSignal(w.fill_done, timeout=120000):
        w.fill_flow.fill_one()
    assert w.state.session.entry(g).previous is not None
    others = [x for x in arm if x != g]
    for x in others[:4]:  # some accepted, the rest still candidates
        w.review.select_gap(x, whole_group=False)
        w.review.accept_one()
    w.review.select_gap(g, whole_group=False)
    assert any(w.state.session.state(x) == ACCEPTED for x in arm) and any(
        w.state.session.state(x) == CANDIDATE for x in arm
    )
    w.playback.seek(g.start + g.frames // 2)
    qtbot.wait(100)
    m, pos = pickable(w.view3d, [x.marker for x in others])
    hover(w.view3d, pos)
    qtbot.waitUntil(lambda: w.view3d.hover_text == w.state.session.labels[m], timeout=10000)
    qtbot.waitUntil(lambda: check_usable(w), timeout=10000)
    if size == SIZES[0]:
        qtbot.waitUntil(lambda: no_empty_band(w), timeout=10000)
    w.fill_area.verticalScrollBar().setValue(0)  # the candidate box at the top of the column
    w.table.view.scrollTo(w.table.view.currentIndex())
    qtbot.wait(50)
    save_shot(w, _name("review", size))

    w.menu_actions.neighbours["side"].trigger()
    qtbot.waitUntil(lambda: bool(painted_cells(w.view3d_panel.grid)), timeout=10000)
    panel = w.view3d_panel  # side by side, the view and the grid share the row, the view keeps more than half
    assert w.view3d.geometry().right() < panel.grid.geometry().left()
    assert w.view3d.width() >= 0.5 * (w.view3d.width() + panel.grid.width())
    save_shot(w, _name("neighbours_side_by_side", size))


@pytest.mark.parametrize("size", SIZES)
def test_bones_screenshots(qtbot, make_window, gui_env, cut_take, size):
    """A linear fill of the elbow through a jump: its sticks red, the bone strip under the curves."""
    import numpy as np

    from gui_helpers import fill

    w = make_window(size)
    assert w.files.open_take(cut_take), gui_env.messages
    w.hint.dismiss()
    s = w.state.session
    gap = next(g for g in s.gaps if s.labels[g.marker].endswith("LELB"))
    w.review.select_gap(gap)
    fill(qtbot, w, "linear")
    worst = w.curves.bones.worst[gap.start : gap.stop]
    w.playback.seek(gap.start + int(np.nanargmax(worst)))  # the frame the elbow is furthest off the arm
    qtbot.wait(50)
    assert w.view3d.figure.red, "the linear elbow is within its bone lengths here"
    qtbot.waitUntil(lambda: check_usable(w), timeout=10000)
    w.table.view.scrollTo(w.table.view.currentIndex())
    qtbot.wait(50)
    save_shot(w, _name("bones", size))


@pytest.mark.parametrize("size", SIZES)
def test_first_start_screenshots(qtbot, make_window, gui_env, size, vendor_path):
    w = make_window(size)
    w.files.open_demo(background=True)  # as at start-up: the note over the painted window
    assert w.busy.isVisible()
    save_shot(w, _name("opening", size))
    qtbot.waitUntil(lambda: w.state.session is not None and not w.busy.active, timeout=60000)
    qtbot.waitUntil(w.hint.isVisible, timeout=10000)
    qtbot.waitUntil(lambda: check_usable(w), timeout=10000)
    w.fill_area.verticalScrollBar().setValue(0)
    save_shot(w, _name("first_use", size))
    w.hint.dismiss()
    assert w.files.open_take(vendor_path("Qualisys.c3d")), gui_env.messages
    qtbot.waitUntil(lambda: bool(w.event_marks.lines), timeout=10000)
    w.timeline.setFocus(QtCore.Qt.OtherFocusReason)
    save_shot(w, _name("events", size))
