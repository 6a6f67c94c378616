"""A window that works at 1024 x 700 and words that match the file, through the real window:
Fill, the progress bar, Cancel and the A/B box in view; the table's State, Quality and Method
unscrolled; status messages whole (tooltip, message log); the wheel over the Fill dock scrolls
it instead of changing a weight; the stage text in the file's frame numbers and in step with
the bar; lengths on the curves in mm for a take in metres; the A/B box comparing priors by
their files; an unfillable gap said in one sentence; the actor named in a group's row."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from conftest import VENDORS
from gui_helpers import demo_filled, fill
from helpers import write_with_gaps
from mocapfill_gui.gui.panels.candidate_box import first_sentence
from mocapfill_gui.gui.panels.fill_actions import stage_of
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.review import provenance

pytestmark = pytest.mark.gui


def whole(widget: QtWidgets.QWidget) -> bool:
    """Shown, and not a pixel of it clipped (by a scroll area, a dock's edge or the window's)."""
    r = widget.visibleRegion().boundingRect()
    return widget.isVisible() and r.width() >= widget.width() - 1 and r.height() >= widget.height() - 1


def wheel(widget: QtWidgets.QWidget, steps: int = -3) -> None:
    """The mouse wheel turned over ``widget`` (negative: towards the user, scrolling down)."""
    pos = QtCore.QPointF(widget.width() / 2, widget.height() / 2)
    ev = QtGui.QWheelEvent(
        pos,
        widget.mapToGlobal(pos),
        QtCore.QPoint(0, 0),
        QtCore.QPoint(0, 120 * steps),
        QtCore.Qt.NoButton,
        QtCore.Qt.NoModifier,
        QtCore.Qt.NoScrollPhase,
        False,
    )
    QtWidgets.QApplication.sendEvent(widget, ev)


@pytest.mark.slow
def test_fill_progress_cancel_and_the_ab_box_stay_in_view_at_1024x700(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env, size=(1024, 700))
    assert (w.width(), w.height()) == (1024, 700)  # nothing in it asks for more than the screen
    qtbot.wait(100)
    panel = w.fill_panel
    for control in (panel.fill_btn, panel.fill_all_btn, panel.progress, panel.cancel_btn, w.candidate_box):
        assert whole(control), control
    w.fill_area.verticalScrollBar().setValue(w.fill_area.verticalScrollBar().maximum())  # the settings scroll...
    qtbot.wait(20)
    for control in (panel.fill_btn, panel.cancel_btn, panel.progress, w.candidate_box):  # ... these do not
        assert whole(control), control
    assert "k 32" in w.candidate_box.a.text()  # the A/B box says what made the fill under review

    # the table's State, Quality and Method in view without scrolling sideways
    view, header = w.table.view, w.table.view.header()
    assert view.horizontalScrollBar().value() == 0
    for name in ("State", "Quality", "Method"):
        i = COLUMNS.index(name)
        assert header.sectionViewportPosition(i) + header.sectionSize(i) <= view.viewport().width(), name
    method_cell = w.table.proxy.index(3, COLUMNS.index("Method"))  # the group row: "prior", whole
    assert view.visualRect(method_cell).width() >= view.fontMetrics().horizontalAdvance("auto:rigid")

    # a fill started and cancelled with the mouse, all at this size
    w.review.select_gap(arm[0])
    w.fill_panel.method.setCurrentText("auto")
    with qtbot.waitSignal(w.fill_cancelled, timeout=120000):
        req = w.fill_flow.fill_selected()
        assert req is not None
        qtbot.waitUntil(panel.cancel_btn.isEnabled, timeout=10000)
        assert whole(panel.cancel_btn) and whole(panel.progress)
        qtbot.mouseClick(panel.cancel_btn, QtCore.Qt.LeftButton)
    assert panel.progress.format() == "idle"


def test_the_wheel_over_a_weight_scrolls_the_dock_and_changes_it_only_with_focus(qtbot, make_window, gui_env):
    w = make_window((1024, 700))
    assert w.files.open_demo(), gui_env.messages
    w.fill_panel.method.setCurrentText("prior")
    qtbot.wait(100)
    bar = w.fill_area.verticalScrollBar()
    assert bar.maximum() > 0  # the settings scroll at this size
    bar.setValue(0)
    motion = w.fill_panel.weight("w_motion")
    before = motion.value()
    wheel(motion.slider)
    assert motion.value() == before and bar.value() > 0  # the dock scrolled, the weight did not move
    bar.setValue(0)
    wheel(motion.spin)
    assert motion.value() == before and bar.value() > 0
    method = w.fill_panel.method.currentText()
    wheel(w.fill_panel.method)
    assert w.fill_panel.method.currentText() == method
    # clicked into, the spin box is the technician's: the wheel changes it there
    motion.spin.setFocus(QtCore.Qt.MouseFocusReason)
    qtbot.waitUntil(motion.spin.hasFocus, timeout=5000)
    scrolled = bar.value()
    wheel(motion.spin, steps=1)
    assert motion.value() != before and bar.value() == scrolled


def test_status_messages_whole_in_the_tooltip_and_the_message_log(qtbot, make_window, gui_env):
    w = make_window((1024, 700))
    assert w.files.open_demo(), gui_env.messages
    long = "auto: filled 14 of 14 gaps in 3.2 s (rigid 9, prior 3, spline 2); every one is a candidate to review"
    w.statusBar().showMessage(long, 8000)
    assert w.statusBar().toolTip() == long
    assert w.status_take.width() + w.status_counts.width() + w.status_frame.width() < 0.8 * w.width()
    w.statusBar().showMessage("another", 8000)
    log = next(a for a in w.actions() if a.text().replace("&", "") == "Message log…")
    log.trigger()
    dlg = next(d for d in w.findChildren(QtWidgets.QDialog) if d.windowTitle() == "Messages")
    text = dlg.text.toPlainText()
    assert long in text and text.index(long) < text.index("another")
    dlg.close()


@pytest.fixture
def qualisys_cut(shared_take, tmp_path):
    """Qualisys.c3d (the file's first frame is 705) with a gap cut at indices 100..139."""
    take = shared_take("Qualisys.c3d", VENDORS)
    assert take.first_frame == 705
    return write_with_gaps(take, [(3, 100, 140)], tmp_path / "qualisys_cut.c3d")


@pytest.mark.slow
def test_the_stage_text_says_the_files_frame_numbers_and_agrees_with_the_bar(qtbot, make_window, gui_env, qualisys_cut):
    w = make_window((1600, 1000))
    assert w.files.open_take(qualisys_cut), gui_env.messages
    s = w.state.session
    gap = s.gaps[0]
    assert (gap.start, gap.stop) == (100, 140) and s.frames_text(gap) == "805..844"
    reports: list[str] = []
    w.fills.progress.connect(lambda _f, m: reports.append(m))
    shown: list[tuple[str, str]] = []  # (bar, line) as the panel drew them
    bar = w.fill_panel.action_bar
    bar.ticker.timeout.connect(lambda: shown.append((bar.progress.text(), bar.stage.text())))
    w.review.select_gap(gap)
    fill(qtbot, w, "auto", timeout=120000)
    said = [m for m in reports if "frame" in m and re.search(r"\d+\s*(\.\.|-)\s*\d+", m)]
    assert said, reports[:10]
    for m in said:
        for a, b in re.findall(r"frames? (\d+)\s*(?:\.\.|-)\s*(\d+)", m):
            assert 705 <= int(a) <= int(b) <= 705 + 339, m  # the file's numbers, never 0-based ones
    assert any("805..844" in m for m in said)
    assert shown
    for text, line in shown:
        words = text.rpartition(" ")[0]  # the bar: "testing spline 40%"
        assert not words or line.startswith(words.rstrip("…")), (text, line)
    assert stage_of("testing prior near the gap at frames 805..844 (group 1 of 1), round 1 of 4: x") == "testing prior"


def test_a_take_in_metres_has_its_curves_in_mm_with_plain_axis_titles(
    qtbot, make_window, gui_env, shared_take, tmp_path
):
    take = shared_take("FP_Type1.c3d", VENDORS)
    cut = write_with_gaps(take, [(0, 200, 230)], tmp_path / "metres.c3d")
    w = make_window((1600, 1000))
    assert w.files.open_take(cut), gui_env.messages
    assert w.state.take.units == "m"
    g = w.state.session.gaps[0]
    w.review.select_gap(g)
    fill(qtbot, w, "spline")
    y = w.curves.data[0].yData  # all of it (the plot draws what is in view)
    metres = w.state.take.positions[:, g.marker, 0]
    ok = np.isfinite(y) & np.isfinite(metres)  # the recorded samples (the gap holds the fill)
    assert ok.sum() > 500 and np.allclose(y[ok], 1000.0 * metres[ok])  # mm on screen
    cy = w.curves.cands[0].yData
    c = w.state.session.entry(g).candidate
    assert np.allclose(cy[np.isfinite(cy)][1:-1], 1000.0 * c.values[:, 0])
    for p in (*w.curves.plots, *w.curves.motion.plots, w.curves.bones.plot):
        axis = p.getAxis("left")
        assert "x0.001" not in axis.labelString() and "(m)" not in axis.labelString()
        assert axis.autoSIPrefixScale == 1.0
    assert "(mm)" in w.curves.axis_titles[w.curves.plots[0].getAxis("left")]


def test_no_false_another_prior_when_the_same_files_come_back(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env)
    assert "another prior" not in w.candidate_box.diff.text()
    w.close()
    # the next start opens the demo in the background, as the application does; the prior comes after
    again = make_window()
    call = again.files.open_demo(background=True)
    with qtbot.waitSignal(call.finished, timeout=60000):
        pass
    qtbot.waitUntil(lambda: again.state.prior.paths is not None, timeout=10000)
    g = next(x for x in again.state.session.gaps if x.marker == arm[0].marker)
    again.review.select_gap(g)
    assert again.state.session.entry(g).candidate is not None
    assert "another prior" not in again.candidate_box.diff.text(), again.candidate_box.diff.text()
    # and by their files, however the paths are written
    paths = list(again.state.prior.paths)
    assert provenance.same_files(paths, [p.replace("/", "//") for p in reversed(paths)])
    assert not provenance.same_files(paths, paths[:-1])


@pytest.fixture
def end_cut(shared_take, tmp_path):
    """01_01 with LELB missing from frame index 2700 to the end: nothing after it to join."""
    take = shared_take("01_01.c3d")
    folder = tmp_path / "takes"
    folder.mkdir()
    return write_with_gaps(take, [(take.canonical.index("LELB"), 2700, take.n_frames)], folder / "end.c3d")


def test_an_unfillable_gap_is_one_sentence_with_details_on_demand(qtbot, make_window, gui_env, end_cut):
    w = make_window()
    assert w.files.open_take(end_cut), gui_env.messages
    s = w.state.session
    g = next(x for x in s.gaps if x.stop == w.state.take.n_frames and s.labels[x.marker].endswith("LELB"))
    w.review.select_gap(g, whole_group=False)
    box = w.candidate_box
    height = box.height()
    fill(qtbot, w, "linear")
    e = s.entry(g)
    assert e.candidate is None and "needs visible" in e.note  # the engine's whole reason
    doc = QtGui.QTextDocument()
    doc.setHtml(box.a.text())
    words = doc.toPlainText()
    assert words == "Not filled: gap touches the end of the take. details", words
    assert box.height() == height  # the box keeps its height: nothing below it moves
    box.a.linkActivated.emit("details")
    _level, _title, text = gui_env.messages[-1]
    assert e.note in text and s.labels[g.marker] in text and s.frames_text(g) in text
    assert first_sentence("no method could fill this gap (linear: gap touches the end; spline: …)") == (
        "no method could fill this gap"
    )


@pytest.mark.slow
def test_a_group_row_names_its_actor(qtbot, make_window, gui_env, two_actors, tmp_path):
    path = tmp_path / "takes" / "ben_and_anna.c3d"  # the window writes its review beside it
    path.parent.mkdir()
    path.write_bytes(two_actors[0].read_bytes())
    w = make_window((1600, 1000))
    assert w.files.open_take(path), gui_env.messages
    s, model = w.state.session, w.table.proxy
    names = set()
    for r in range(model.rowCount()):
        text = model.index(r, 0).data()
        if text and text.endswith(" markers"):
            names.add(text.partition(" · ")[0])
            assert " · " in text, text  # "Ben · 14 markers", not "14 markers"
    assert names and names <= set(s.subjects) and len(names) >= 2
