"""The check's findings through the real window: a take with a label swap, a spike and an unlabelled
fragment in a gap is checked when it opens; each finding is listed beside the gaps, drawn on the
timeline with its glyph, shown before and after its fix, accepted (and undone, and accepted again);
the cut spike becomes a gap that is filled and accepted; a stretch picked on the timeline is cut by
hand and the cut undone; the exported file's fixed samples are the clean take's."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore

from gui_helpers import drag, fill
from helpers import write_with_faults
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine import FindingKind
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE
from mocapfill_gui.review.store import read_review

pytestmark = pytest.mark.gui


@pytest.fixture
def faulty(shared_take, tmp_path):
    folder = tmp_path / "takes"
    folder.mkdir()
    return write_with_faults(shared_take("85_02.c3d"), folder / "faulty.c3d")


def _open(qtbot, make_window, gui_env, path):
    w = make_window()
    with qtbot.waitSignal(w.check_done, timeout=60000) as done:
        assert w.files.open_take(path), gui_env.messages
    assert done.args == [3]
    return w


def _key(w, kind):
    return next(k for k in w.state.session.findings.keys if w.state.session.findings.entry(k).finding.kind == kind)


def test_a_take_with_each_fault_is_fixed_filled_and_exported_as_the_clean_take(qtbot, make_window, gui_env, faulty):
    path, faults, truth = faulty
    w = _open(qtbot, make_window, gui_env, path)
    panel = w.findings_panel
    assert panel.model.rowCount() == 3 and w.findings_dock.windowTitle() == "Findings (3)"
    assert [panel.model.data(panel.model.index(r, 1)) for r in range(3)] == ["swap", "spike", "fragment"]
    assert sorted(w.finding_marks.drawn()[CANDIDATE]) == sorted(w.state.session.findings.keys)
    assert len(w.finding_marks.glyphs.data) == 3
    frag, rfhd = faults["fragment"][0]
    gap = Gap(rfhd, 600, 690)
    w.review.select_gap(gap)
    assert (
        w.candidate_box.fragment.isVisible()
        and "from unlabelled *7, frames 601..690" in w.candidate_box.fragment.text()
    )

    # the swap: selected, shown before and after in 3-D, accepted, undone, accepted again
    w.findings_dock.raise_()
    swap = _key(w, FindingKind.SWAP)
    panel.select(swap)
    assert w.state.finding == swap and w.finding_marks.current.isVisible()
    a, b = faults["swap"][0]
    assert 200 <= w.playback.frame < 260 and w.view3d.selected_marker in (a, b)
    np.testing.assert_array_equal(
        w.state.display.positions[230, a], truth[230, a]
    )  # after: the fix shown before it is decided
    panel.before.setChecked(True)
    np.testing.assert_array_equal(w.state.display.positions[230, a], truth[230, b])  # as recorded: swapped
    panel.before.setChecked(False)
    qtbot.mouseClick(panel.accept_btn, QtCore.Qt.LeftButton)
    assert w.state.session.findings.entry(swap).decision == ACCEPTED
    np.testing.assert_array_equal(w.state.display.positions[230, a], truth[230, a])  # after: exchanged back
    panel.before.setChecked(True)
    np.testing.assert_array_equal(w.state.display.positions[230, a], truth[230, b])  # before, for comparison
    panel.before.setChecked(False)
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    assert w.state.session.findings.entry(swap).decision is None
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier | QtCore.Qt.ShiftModifier)
    assert w.state.session.findings.entry(swap).decision == ACCEPTED and w.undo_stack.undoText().startswith(
        "Accept swap"
    )

    # the fragment, from its gap's first candidate: the gap closes, *7 is empty
    w.review.select_gap(gap)
    qtbot.mouseClick(w.candidate_box.take_fragment, QtCore.Qt.LeftButton)
    assert gap not in w.state.session.entries and not [g for g in w.state.session.gaps if g.marker == frag]
    np.testing.assert_array_equal(w.state.display.positions[600:690, rfhd], truth[600:690, rfhd])

    # the spike: its cut becomes a gap, filled with rigid and accepted
    panel.select(_key(w, FindingKind.SPIKE))
    qtbot.mouseClick(panel.accept_btn, QtCore.Qt.LeftButton)
    rkne = faults["spike"][0][0]
    cut = Gap(rkne, 500, 503)
    assert cut in w.state.session.entries and w.table.model.rowCount() >= 1
    w.review.select_gap(cut)
    fill(qtbot, w, "rigid")
    qtbot.keyClick(w, QtCore.Qt.Key_A)
    assert w.state.session.state(cut) == ACCEPTED

    # a hand cut: frames of two markers picked with Ctrl+drag on the timeline, cut (X), undone
    vb = w.timeline.getPlotItem().getViewBox()
    lelb, lfrm = w.state.take.canonical.index("LELB"), w.state.take.canonical.index("LFRM")
    w.timeline.show_gap(Gap(lelb, 300, 360))
    rows = sorted([w.timeline.row_of(lelb), w.timeline.row_of(lfrm)])
    start = QtCore.QPointF(w.timeline.mapFromScene(vb.mapViewToScene(QtCore.QPointF(300, rows[0]))))
    stop = QtCore.QPointF(w.timeline.mapFromScene(vb.mapViewToScene(QtCore.QPointF(359, rows[-1]))))
    drag(w.timeline.viewport(), start, stop, QtCore.Qt.ControlModifier)
    picked = w.finding_marks.stretch
    assert (
        picked is not None
        and {lelb, lfrm} <= set(picked[0])
        and abs(picked[1] - 300) <= 1
        and abs(picked[2] - 360) <= 1
    )
    qtbot.keyClick(w, QtCore.Qt.Key_X)
    cut_gaps = [g for g in w.state.session.gaps if g.marker in (lelb, lfrm) and g.start == picked[1]]
    assert len(cut_gaps) >= 2 and w.undo_stack.undoText().startswith("Cut ")
    qtbot.keyClick(w, QtCore.Qt.Key_Z, QtCore.Qt.ControlModifier)
    assert not [g for g in w.state.session.gaps if g.marker in (lelb, lfrm)]

    out = gui_env.tmp / "clean.c3d"
    report = w.exports.export_to(out, checked=True, notify=False)
    assert report is not None and report.edited > 0
    back = load_take(out).positions
    keep = [m for m in range(truth.shape[1]) if m != rkne]
    np.testing.assert_array_equal(back[:, keep], truth[:, keep])
    np.testing.assert_array_equal(back[:500, rkne], truth[:500, rkne])
    assert np.abs(back[500:503, rkne] - truth[500:503, rkne]).max() < 10  # the cut spike, filled

    # the decisions are in the autosave, as the take will open again
    saved, _ = read_review(load_take(path))
    assert saved.findings.checked and saved.findings.counts()[ACCEPTED] == 3
    assert cut in saved.entries and saved.state(cut) == ACCEPTED and not [g for g in saved.gaps if g.marker == frag]
