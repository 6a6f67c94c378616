"""The selected fill's local tests drawn over the real trajectory on the curves (T)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore

from gui_helpers import fill, save_shot
from helpers import write_with_gaps
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.settings import make_settings
from mocapfill_gui.gui.style import TEST_COLOUR

pytestmark = pytest.mark.gui
CUT = ("LWRA", 1500, 1620)  # 1 s at 120 Hz


@pytest.fixture
def wrist_take(shared_take, tmp_path):
    real = shared_take("01_01.c3d")
    folder = tmp_path / "takes"
    folder.mkdir()
    label, a, b = CUT
    return write_with_gaps(real, [(real.canonical.index(label), a, b)], folder / "01_01_wrist.c3d")


def _the_gap(w):
    return next(g for g in w.state.session.gaps if w.state.take.canonical[g.marker] == CUT[0] and g.start == CUT[1])


def _check_drawn(w, gap) -> None:
    """The overlay's items hold exactly the evidence: test values between real border samples."""
    ev = w.state.session.entry(gap).candidate.evidence
    overlay = w.curves.tests
    assert ev is not None and ev.tests and overlay.evidence is ev
    pos = w.state.take.positions[:, gap.marker]
    for axis, curve in enumerate(overlay.curves):
        x, y = curve.xData, curve.yData  # as given, not clipped to the view
        assert curve.opts["pen"].style() == QtCore.Qt.DashLine
        breaks = np.flatnonzero(np.isnan(x))
        pieces = np.split(np.arange(len(x)), breaks + 1)[: len(breaks)]  # one run of samples per test
        assert len(pieces) == len(ev.tests)
        for t, piece in zip(ev.tests, pieces):
            piece = piece[:-1]  # the NaN that ends it
            assert np.array_equal(x[piece], np.arange(t.start - 1, t.stop + 1))  # with a real sample each side
            assert np.array_equal(y[piece][1:-1], t.values[:, axis].astype(float))
            assert y[piece][0] == pos[t.start - 1, axis] and y[piece][-1] == pos[t.stop, axis]
            assert np.isfinite(pos[t.start : t.stop]).all()  # drawn over the real trajectory
    to_mm = w.state.fill_context().to_mm
    assert [lab.textItem.toPlainText() for lab in overlay.labels] == [f"{t.error * to_mm:.1f} mm" for t in ev.tests]
    lo, hi = w.curves.plots[0].getViewBox().viewRange()[0]
    assert all(lo <= t.start and t.stop <= hi for t in ev.tests)  # the view widened to show them
    assert overlay.key.isVisible()
    assert overlay.key_texts[0].startswith(f"white dashed: local tests of {ev.method} · RMS error ")
    assert "white dashed" in overlay.key.text  # the key names the colour, whichever of its texts fits


@pytest.mark.slow
def test_auto_s_local_tests_overlay_the_curves_and_come_back_with_the_take(qtbot, make_window, gui_env, wrist_take):
    w = make_window((1600, 1000))
    assert w.files.open_take(wrist_take), gui_env.messages
    gap = _the_gap(w)
    w.review.select_gap(gap)
    assert not w.menu_actions.tests.isChecked()
    [outcome] = fill(qtbot, w, "auto", timeout=180000)
    assert outcome.method.startswith("auto:") and outcome.evidence.tests
    assert not any(c.xData is not None and len(c.xData) for c in w.curves.tests.curves)  # off
    w.setFocus()
    qtbot.keyClick(w, QtCore.Qt.Key_T)
    assert w.menu_actions.tests.isChecked() and w.curves.tests.on
    _check_drawn(w, gap)
    assert tuple(w.curves.tests.curves[0].opts["pen"].color().getRgb()[:3]) == TEST_COLOUR
    w.hint.dismiss()
    qtbot.wait(100)
    save_shot(w, "local_tests_1600x1000.png")

    # an explicit rigid fill runs no local test: the legend and the status line say so
    w.fill_panel.donors.clearSelection()
    [rigid] = fill(qtbot, w, "rigid")
    assert rigid.evidence is None and not w.curves.tests.labels
    assert w.curves.tests.key_texts[0] == "local tests: rigid runs none" and w.curves.tests.key.isVisible()
    w.review.select_gap(gap)
    assert "rigid runs no local tests" in w.statusBar().currentMessage()
    assert "rigid runs no local tests" in w.menu_actions.tests.toolTip()
    w.undo_stack.undo()  # the auto fill again
    assert w.state.session.entry(gap).candidate.method.startswith("auto:")
    _check_drawn(w, gap)
    w.close()

    # reopened in a new window: the toggle is remembered and the tests come back from the autosave;
    # the window's own layout is forgotten, so it opens at 1024 x 700 as on a first start
    settings = make_settings()
    assert settings.get(keys.LOCAL_TESTS) is True
    settings.forget_layouts()
    settings.sync()
    w2 = make_window((1024, 700))
    assert w2.menu_actions.tests.isChecked()
    assert w2.files.open_take(wrist_take), gui_env.messages
    w2.review.select_gap(gap)
    back = w2.state.session.entry(gap).candidate.evidence
    assert back is not None and [(t.start, t.stop, t.error) for t in back.tests] == [
        (t.start, t.stop, t.error) for t in outcome.evidence.tests
    ]
    _check_drawn(w2, gap)
    key = w2.curves.tests.key
    assert key.boundingRect().width() <= w2.curves.width()  # the key line fits the narrow pane
    qtbot.wait(100)
    save_shot(w2, "local_tests_1024x700.png")
    qtbot.keyClick(w2, QtCore.Qt.Key_T)
    assert not w2.curves.tests.on and not w2.curves.tests.labels and not w2.curves.tests.key.isVisible()


def test_a_gap_without_a_fill_says_why_the_overlay_is_empty(qtbot, make_window, gui_env, wrist_take):
    w = make_window()
    assert w.files.open_take(wrist_take), gui_env.messages
    gap = _the_gap(w)
    w.review.select_gap(gap)
    w.menu_actions.tests.trigger()
    assert w.curves.tests.on and not w.curves.tests.labels
    assert "has no fill yet" in w.statusBar().currentMessage()
    assert w.curves.tests.key_texts[0] == "local tests: no fill" and w.curves.tests.key.isVisible()
    [lin] = fill(qtbot, w, "linear")  # linear's estimate is a hold-out: its tests are drawn at once
    assert lin.evidence is not None and lin.evidence.method == "linear"
    _check_drawn(w, gap)
