"""What the GUI tests share besides fixtures (those are in conftest.py): driving the window
(a click on a gap, a fill, a hover), reading what it shows (pixels of a colour, rows in view)
and checking its layout. Imported by test modules; Qt is imported here, so the non-GUI tests
never load it."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from conftest import REPO

# Screenshots go to tests/artifacts (not tracked) so a test run leaves the work tree clean;
# MOCAPFILL_UPDATE_SCREENSHOTS=1 writes them to docs/screenshots, the copies the docs show.
SHOTS = REPO / ("docs/screenshots" if os.environ.get("MOCAPFILL_UPDATE_SCREENSHOTS") else "tests/artifacts/screenshots")


def save_shot(window, name: str) -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    out = SHOTS / name
    assert window.grab().save(str(out))
    return out


def click_gap(qtbot, timeline, gap) -> None:
    """A click on ``gap`` in the timeline, its row scrolled into view first (as a technician
    scrolls a short timeline to the row before clicking it)."""
    timeline.show_gap(gap)
    vb = timeline.getPlotItem().getViewBox()
    scene = vb.mapViewToScene(QtCore.QPointF((gap.start + gap.stop) / 2, gap.marker))
    pos = timeline.mapFromScene(scene)
    qtbot.mouseClick(timeline.viewport(), QtCore.Qt.LeftButton, pos=pos)


def fill(qtbot, w, method="linear", timeout=30000):
    """Fill the selected gap (group) with ``method`` and wait for the result."""
    w.fill_panel.method.setCurrentText(method)
    with qtbot.waitSignal(w.fill_done, timeout=timeout) as blocker:
        w.fill_flow.fill_selected()
    return blocker.args[0]


def demo_filled(qtbot, make_window, gui_env, size=(1500, 920)):
    """The demo with its both-arms gap filled from the demo prior; the playhead inside the gap."""
    from mocapfill_gui.demo.files import ARM_GAP
    from mocapfill_gui.review.session import CANDIDATE

    w = make_window(size)
    assert w.files.open_demo(), gui_env.messages
    arm = [g for g in w.state.session.gaps if w.state.session.labels[g.marker] in ARM_GAP[0]]
    w.table.select_many(arm)
    with qtbot.waitSignal(w.fill_done, timeout=120000):
        w.fill_flow.fill_selected()
    assert all(w.state.session.state(g) == CANDIDATE for g in arm)
    g = w.state.selected
    w.playback.seek(g.start + g.frames // 2)
    qtbot.wait(50)  # lets the views repaint; what the tests read is drawn on demand (grab)
    return w, arm


def hover(view, pos: QtCore.QPointF) -> None:
    """A mouse move with no button held, as the pointer passing over the view sends."""
    ev = QtGui.QMouseEvent(
        QtCore.QEvent.MouseMove,
        pos,
        view.mapToGlobal(pos),
        QtCore.Qt.NoButton,
        QtCore.Qt.NoButton,
        QtCore.Qt.NoModifier,
    )
    QtWidgets.QApplication.sendEvent(view, ev)


def pickable(view, markers) -> tuple[int, QtCore.QPointF]:
    """A marker drawn where no other marker is nearer (wrist markers sit close together)."""
    for m in markers:
        pos = view.screen_position(m)
        if pos is not None and view.marker_at(pos.x(), pos.y()) == m:
            return m, pos
    raise AssertionError("no marker can be picked on its own in this view")


def colour_pixels(img: QtGui.QImage, rgb, tol: int = 40) -> int:
    """Pixels within ``tol`` of ``rgb`` on every channel."""
    ptr = img.convertToFormat(QtGui.QImage.Format_RGB888)
    a = np.frombuffer(ptr.constBits(), np.uint8).reshape(ptr.height(), ptr.bytesPerLine())[:, : ptr.width() * 3]
    a = a.reshape(ptr.height(), ptr.width(), 3).astype(int)
    return int((np.abs(a - np.asarray(rgb)) <= tol).all(axis=2).sum())


def painted_cells(grid) -> list:
    """The neighbour grid's cells as a paint draws them now."""
    grid.grab()
    return grid.cells


def visible_rows(w) -> float:
    v = w.table.view
    return v.viewport().height() / max(v.sizeHintForRow(0), 1)


def whole(widget) -> bool:
    """Shown, and not a pixel of it clipped (by a scroll area, a dock's edge or the window's)."""
    r = widget.visibleRegion().boundingRect()
    return widget.isVisible() and r.width() >= widget.width() - 1 and r.height() >= widget.height() - 1


def check_usable(w) -> None:
    """At any size: the gap table shows its minimum of rows, its State, Quality and Method
    unscrolled and the Seconds figures whole, dock titles whole, Fill, the bar, Cancel and the
    candidate box in view (the settings scroll to any control), timeline labels readable."""
    from mocapfill_gui.gui.table.models import COLUMNS
    from mocapfill_gui.gui.window.layout import MIN_TABLE_ROWS

    assert visible_rows(w) >= MIN_TABLE_ROWS - 0.5
    for dock in (w.fill_dock, w.table_dock):  # dock titles whole
        assert dock.fontMetrics().horizontalAdvance(dock.windowTitle()) < dock.width() - 40
    view, header = w.table.view, w.table.view.header()
    sec = COLUMNS.index("Seconds")
    figures = header.fontMetrics().horizontalAdvance("00.00") + 6
    assert not view.isColumnHidden(sec) and header.sectionSize(sec) >= figures
    for name in ("State", "Quality", "Method"):
        i = COLUMNS.index(name)
        assert header.sectionViewportPosition(i) + header.sectionSize(i) <= view.viewport().width(), name
    panel = w.fill_panel
    for control in (panel.fill_btn, panel.fill_all_btn, panel.progress, panel.cancel_btn, w.candidate_box):
        assert whole(control), control
    w.fill_area.ensureWidgetVisible(panel.donors if panel.donors.isVisible() else panel.prior_btn)
    assert w.timeline.label_points >= 7.5


def no_empty_band(w) -> None:
    """The Fill dock no taller than its content: the rest of the column is the gap table's."""
    chrome = w.fill_dock.height() - w.fill_area.height()
    assert w.fill_dock.height() <= w.fill_area.sizeHint().height() + chrome + 4
    assert w.fill_dock.height() + w.table_dock.height() >= w.height() * 0.6


def resized(qtbot, w, width: int, height: int, check, timeout: int = 10000) -> None:
    """Resize the window and wait until ``check(w)`` passes (the layout settles through events,
    however long the X server and the machine take); ``check`` raises AssertionError meanwhile."""
    w.resize(width, height)
    qtbot.waitUntil(lambda: (w.width(), w.height()) == (width, height), timeout=timeout)
    qtbot.waitUntil(lambda: check(w), timeout=timeout)


def drag(view, a: QtCore.QPointF, b: QtCore.QPointF, modifiers=QtCore.Qt.NoModifier, steps: int = 6) -> None:
    """A left-button drag from ``a`` to ``b`` with ``modifiers`` held, as the pointer sends it: the
    moves carry the held button (QTest's mouse moves do not, so pyqtgraph would see no drag)."""
    left, none = QtCore.Qt.LeftButton, QtCore.Qt.NoButton

    def send(kind, pos, button, buttons) -> None:
        ev = QtGui.QMouseEvent(kind, pos, view.mapToGlobal(pos), button, buttons, modifiers)
        QtWidgets.QApplication.sendEvent(view, ev)

    send(QtCore.QEvent.MouseButtonPress, a, left, left)
    for k in range(1, steps + 1):
        send(QtCore.QEvent.MouseMove, a + (b - a) * (k / steps), none, left)
    send(QtCore.QEvent.MouseButtonRelease, b, left, none)
