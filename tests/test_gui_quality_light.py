"""The traffic light on fill quality in the gap table (thresholds in mm whatever the take's unit)."""

from __future__ import annotations

import pytest
from PySide6 import QtCore, QtGui

from gui_helpers import save_shot
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui.settings import QUALITY_AMBER, QUALITY_GREEN, AppSettings
from mocapfill_gui.gui.style import QUALITY_COLOURS
from mocapfill_gui.gui.table import quality_light
from mocapfill_gui.gui.table.models import COLUMNS
from mocapfill_gui.gui.table.roles import UPPER_ROLE

pytestmark = pytest.mark.gui


def test_thresholds_are_in_mm():
    assert quality_light.light(None) is None
    assert quality_light.light(4.0) == "green" and quality_light.light(quality_light.GREEN_MM) == "green"
    assert quality_light.light(20.0) == "amber" and quality_light.light(31.0) == "red"
    strict = quality_light.Thresholds(2.0, 5.0)
    assert [quality_light.light(q, strict) for q in (2.0, 4.0, 6.0)] == ["green", "amber", "red"]


def test_saved_thresholds_that_make_no_sense_fall_back_to_the_defaults(tmp_path):
    s = AppSettings(QtCore.QSettings(str(tmp_path / "s.ini"), QtCore.QSettings.Format.IniFormat))
    for green, amber in ((20.0, 5.0), (-1.0, 5.0), ("x", 5.0)):
        s.qs.setValue(QUALITY_GREEN.key, green)
        s.qs.setValue(QUALITY_AMBER.key, amber)
        assert quality_light.Thresholds.load(s) == quality_light.Thresholds()
    quality_light.Thresholds(3.0, 12.5).save(s)
    assert quality_light.Thresholds.load(s) == quality_light.Thresholds(3.0, 12.5)


def _dot(view, index) -> tuple[int, int, int]:
    rect = view.visualRect(index)
    image = view.viewport().grab().toImage()
    size = max(6, min(10, rect.height() - 8))
    pixel = QtGui.QColor(image.pixel(rect.left() + 4 + size // 2, rect.center().y() + 1))
    return pixel.red(), pixel.green(), pixel.blue()


def _close(got, colour) -> bool:
    return max(abs(a - b) for a, b in zip(got, QUALITY_COLOURS[colour])) <= 8


@pytest.mark.slow
def test_the_quality_column_shows_a_light_for_each_fill(qtbot, make_window, gui_env, cut_take, monkeypatch):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    w.table.select_many(list(w.state.session.gaps))
    w.state.selected = w.state.session.gaps[0]
    with qtbot.waitSignal(w.fill_done, timeout=60000):
        w.fill_panel.method.setCurrentText("linear")
        w.fill_flow.request_fill(list(w.state.session.gaps))
    view, column = w.table.view, COLUMNS.index("Quality")
    assert isinstance(view.itemDelegateForColumn(column), quality_light.QualityLight)
    seen = set()
    model = view.model()
    for row in range(model.rowCount()):
        index = model.index(row, column)
        upper = index.data(UPPER_ROLE)  # the light reads the upper end of the range shown ("12, 7–20")
        colour = quality_light.light(upper) if upper is not None else None
        if colour is None:
            continue
        assert index.data(QtCore.Qt.DisplayRole).endswith(f"{upper:.0f}" if upper >= 10 else f"{upper:.1f}")
        seen.add(colour)
        # the dot is painted where the delegate says, in its colour
        got = _dot(view, index)
        assert _close(got, colour), (got, colour)
    assert len(seen) >= 2  # linear fills of 0.1-1 s gaps are not all alike
    save_shot(w, "quality_light.png")

    # a stricter studio: every fill over 0.5 mm is red, at once and in the next window too
    def set_strict(dlg):
        dlg.green.setValue(0.2)
        dlg.amber.setValue(0.5)
        return True

    monkeypatch.setattr(dialogs, "run_dialog", set_strict)
    action = next(a for a in w.actions() if a.text().startswith("&Quality light thresholds"))
    action.trigger()
    assert w.quality_light.limits == quality_light.Thresholds(0.2, 0.5)
    for row in range(model.rowCount()):
        index = model.index(row, column)
        upper = index.data(UPPER_ROLE)
        if upper is not None and upper > 0.5:
            assert _close(_dot(view, index), "red")
    w.close()
    w2 = make_window()
    assert w2.quality_light.limits == quality_light.Thresholds(0.2, 0.5)
