"""The traffic light on fill quality in the gap table (thresholds in mm whatever the take's unit)."""

from __future__ import annotations

import pytest
from PySide6 import QtCore, QtGui

from mocapfill_gui.gui import quality_light
from mocapfill_gui.gui.gap_table import COLUMNS
from test_gui import cut_take, fill, gui_env, make_window, save_shot  # noqa: F401

pytestmark = pytest.mark.gui


def test_thresholds_are_in_mm():
    assert quality_light.light(None) is None
    assert quality_light.light(4.0) == "green" and quality_light.light(quality_light.GREEN_MM) == "green"
    assert quality_light.light(20.0) == "amber" and quality_light.light(31.0) == "red"


def test_the_quality_column_shows_a_light_for_each_fill(qtbot, make_window, gui_env, cut_take):  # noqa: F811
    w = make_window()
    assert w.open_take(cut_take), gui_env.messages
    w.table.select_many(list(w.session.gaps))
    w.selected = w.session.gaps[0]
    with qtbot.waitSignal(w.fill_done, timeout=60000):
        w.fill_panel.method.setCurrentText("linear")
        w.request_fill(list(w.session.gaps))
    view, column = w.table.view, COLUMNS.index("Quality")
    assert isinstance(view.itemDelegateForColumn(column), quality_light.QualityLight)
    seen = set()
    model = view.model()
    for row in range(model.rowCount()):
        index = model.index(row, column)
        text = index.data(QtCore.Qt.DisplayRole)
        colour = quality_light.light(float(text)) if text else None
        if colour is None:
            continue
        seen.add(colour)
        # the dot is painted where the delegate says, in its colour
        rect = view.visualRect(index)
        image = view.viewport().grab().toImage()
        size = max(6, min(10, rect.height() - 8))
        pixel = QtGui.QColor(image.pixel(rect.left() + 4 + size // 2, rect.center().y() + 1))
        got = (pixel.red(), pixel.green(), pixel.blue())
        assert max(abs(a - b) for a, b in zip(got, quality_light.COLOURS[colour])) <= 8, (got, colour)
    assert len(seen) >= 2  # linear fills of 0.1-1 s gaps are not all alike
    save_shot(w, "quality_light.png")
