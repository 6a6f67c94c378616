"""Error ranges in the review window: the table shows each fill's range and its group's, sorted by
the upper end; "Accept all better than" takes a group whole or leaves it whole, splits it only on
Shift+click, says what it took and what it left, and keeps its limit for the next window."""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from gui_helpers import save_shot
from helpers import write_with_gaps
from mocapfill_gui.engine import BODY_PARTS
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.gui.table.roles import GROUP_ROLE, SORT_ROLE, UPPER_ROLE
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE

pytestmark = pytest.mark.gui
QUALITY = COLUMNS.index("Quality")


@pytest.fixture
def arm_take(shared_take, tmp_path):
    """01_01 with its left arm hidden for 1 s and two lone gaps elsewhere."""
    real = shared_take("01_01.c3d")
    i = real.canonical.index
    cuts = [(i(m), 600, 720) for m in BODY_PARTS["left arm"]] + [(i("RKNE"), 1000, 1030), (i("LFHD"), 2000, 2012)]
    folder = tmp_path / "takes"
    folder.mkdir()
    return write_with_gaps(real, cuts, folder / "01_01_arm.c3d")


def _rows(w):
    """(index of the Quality cell, the gaps its row stands for) of every top-level row."""
    model = w.table.view.model()
    out = []
    for row in range(model.rowCount()):
        index = model.index(row, QUALITY)
        out.append((index, model.index(row, 0).data(GROUP_ROLE)))
    return out


def test_ranges_in_the_table_and_a_grouped_accept_through_the_real_window(qtbot, make_window, gui_env, arm_take):
    w = make_window()
    assert w.files.open_take(arm_take), gui_env.messages
    with qtbot.waitSignal(w.fill_done, timeout=60000):
        w.fill_panel.method.setCurrentText("linear")
        w.fill_flow.fill_pending()
    s = w.state.session
    cut = {(600, 720), (1000, 1030), (2000, 2012)}  # 01_01 has gaps of its own too
    mine = [g for g in s.gaps if (g.start, g.stop) in cut]
    assert len(mine) == 9
    assert all(s.entry(g).state == CANDIDATE and s.entry(g).candidate.error_range for g in mine)
    rows = _rows(w)
    arm = next(gaps for _, gaps in rows if set(gaps) <= set(mine) and len(gaps) == 7)
    group = s.entry(arm[0]).candidate.error_range.group
    assert group is not None
    # the group's row shows the group's range, "centre, low–high" in mm, and says what it rests on
    index = next(i for i, gaps in rows if gaps == arm)
    assert index.data(QtCore.Qt.DisplayRole) == group.short()
    assert index.data(UPPER_ROLE) == pytest.approx(group.high)
    assert "in the calibration" in index.data(QtCore.Qt.ToolTipRole)
    # each marker's row its own range
    w.table.view.expand(w.table.view.model().index(index.row(), 0))
    parent = w.table.view.model().index(index.row(), 0)
    child = w.table.view.model().index(0, QUALITY, parent)
    member = child.data(GROUP_ROLE)[0]
    assert child.data(QtCore.Qt.DisplayRole) == s.entry(member).candidate.error_range.marker.short()
    # the A box: the range and its basis on a line of their own, whole at the start (not pushed out)
    w.review.select_gap(member)
    a = w.candidate_box.a.text()
    assert a.count("<br>") == 1 and f"error {s.entry(member).candidate.error_range.marker.short()} mm:" in a
    # sorted by the upper end
    w.table.view.sortByColumn(QUALITY, QtCore.Qt.AscendingOrder)
    uppers = [i.data(SORT_ROLE) for i, _ in _rows(w)]
    assert uppers == sorted(uppers)
    save_shot(w, "ranges_table.png")

    # a limit above some markers' upper ends but not the group's: the arm stays whole
    highs = sorted(s.entry(g).candidate.error_range.marker.high for g in arm)
    lone = [g for g in mine if g not in arm]
    limit = (highs[0] + group.high) / 2 if highs[0] < group.high else group.high * 1.01
    w.table.threshold.setValue(round(limit, 1))
    limit = w.table.threshold.value()
    qtbot.mouseClick(w.table.better_btn, QtCore.Qt.LeftButton)
    taken = set(s.gaps_in(ACCEPTED))
    whole = group.high < limit
    assert all((g in taken) == whole for g in arm)  # never split
    assert {g for g in lone if g in taken} == {g for g in lone if s.entry(g).candidate.error_range.marker.high < limit}
    title, text = gui_env.messages[-1][1:]
    assert title == "Accept all better than" and "a group as one unit" in text
    if not whole:
        assert "7 markers" in text and "Left waiting" in text and "Shift+click" in text
    # Shift+click: each marker by its own range (undoable as one step)
    w.undo_stack.undo()
    assert not set(s.gaps_in(ACCEPTED)) & set(mine)
    qtbot.mouseClick(w.table.better_btn, QtCore.Qt.LeftButton, QtCore.Qt.ShiftModifier)
    taken = set(s.gaps_in(ACCEPTED))
    assert {g for g in arm if g in taken} == {g for g in arm if s.entry(g).candidate.error_range.marker.high < limit}
    assert "each marker by its own range" in gui_env.messages[-1][2]
    w.close()

    # the limit is kept: the next window starts with it, not with 5 mm
    w2 = make_window()
    assert w2.table.threshold.value() == pytest.approx(limit)
