"""Session housekeeping and start-up through the real window: neighbour poses stored
once per solve, the prior remembered with its take, dialogs that start in the take's folder,
summaries that say what was accepted and what stays missing, a window that paints at once
with a note while the take and the prior load, a layout usable at 1024 x 700 that restores
cleanly, a first-use hint that goes away, drag and drop, and the file's events on the timeline."""

from __future__ import annotations

from pathlib import Path

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from gui_helpers import check_usable, demo_filled, fill, no_empty_band, resized, visible_rows
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.window.prior_choice import DB_FOLDER
from mocapfill_gui.review.session import ACCEPTED, REJECTED

pytestmark = pytest.mark.gui


@pytest.mark.slow
def test_a_both_arms_fill_stores_its_neighbour_poses_once(qtbot, make_window, gui_env):
    w, arm = demo_filled(qtbot, make_window, gui_env)
    folder = w.state.store.folder
    qtbot.waitUntil(lambda: len(list(folder.glob("poses-*.npz"))) == 1, timeout=5000)
    blocks = list(folder.glob("poses-*.npz"))
    traces = [w.state.session.entry(g).candidate.neighbours for g in arm]
    assert traces[0].block_key and all(t.block_key == traces[0].block_key for t in traces)  # one solve, one block
    candidates = sorted(folder.glob("*.npz"))
    assert len(candidates) >= len(arm) + 1
    small = [p for p in candidates if p not in blocks]
    # the per-marker files keep only their tables; the poses are in the one block
    assert max(p.stat().st_size for p in small) * 4 < blocks[0].stat().st_size
    w.close()
    w2 = make_window()
    assert w2.files.open_demo(), gui_env.messages
    e = w2.state.session.entry(arm[0])
    assert e.candidate is not None and e.candidate.neighbours.posed().poses is not None
    assert e.candidate.neighbours.posed().poses.shape == traces[0].posed().poses.shape


@pytest.mark.slow
def test_the_prior_chosen_for_a_take_comes_back_with_it(qtbot, make_window, gui_env, cut_take, take_path):
    prior = [str(take_path("85_02.c3d"))]
    w = make_window()
    w.priors.set_prior(prior, check=False, remember=False)  # as --prior on the command line does
    w.state.prior.pinned = True
    with qtbot.waitSignal(w.prior_checked, timeout=60000):
        assert w.files.open_take(cut_take), gui_env.messages
    assert w.state.session.prior_choice["paths"] == prior
    w.close()
    for setting in (keys.LAST_PRIOR, keys.PRIOR_SETS):  # nothing remembered by marker set or as the last prior
        w.settings.remove(setting)
    w.settings.sync()
    w2 = make_window()
    assert w2.state.prior.paths is None
    with qtbot.waitSignal(w2.prior_checked, timeout=60000):
        assert w2.files.open_take(cut_take), gui_env.messages
    assert w2.state.prior.paths == prior and "85_02" in w2.fill_panel.prior_label.text()


def test_dialogs_start_in_the_takes_folder(qtbot, make_window, gui_env, cut_take, monkeypatch):
    asked = []
    monkeypatch.setattr(dialogs, "choose_open_file", lambda p, title, folder, f: asked.append((title, folder)) or "")
    monkeypatch.setattr(dialogs, "choose_open_files", lambda p, title, folder, f: asked.append((title, folder)) or [])
    monkeypatch.setattr(dialogs, "choose_folder", lambda p, title, folder: asked.append((title, folder)) or "")
    monkeypatch.setattr(dialogs, "choose_save_file", lambda p, title, sugg, f: asked.append((title, sugg)) or "")
    monkeypatch.setattr(dialogs, "choose", lambda p, title, text, choices: DB_FOLDER)
    elsewhere = gui_env.tmp / "elsewhere"
    elsewhere.mkdir()
    w = make_window()
    for setting in (keys.OPEN_FOLDER, keys.PRIOR_FOLDER, keys.EXPORT_FOLDER):
        w.settings.set(setting, str(elsewhere))  # where the last dialog of each kind ended
    assert w.files.open_take(cut_take), gui_env.messages
    g = w.state.session.gaps[0]
    w.review.select_gap(g, whole_group=False)
    fill(qtbot, w)
    w.review.accept_one()
    w.files.open_take_dialog()
    w.priors.open_prior_dialog()
    w.priors.build_prior_dialog()
    w.exports.export_dialog()
    here = str(Path(cut_take).parent)
    assert [t for t, _ in asked] == [
        "Open C3D take",
        "Prior database folder",
        "Takes for the new prior database",
        "Export cleaned C3D",
    ]
    assert [str(Path(f)) if i < 3 else str(Path(f).parent) for i, (_, f) in enumerate(asked)] == [here] * 4


def test_summaries_say_what_was_accepted_rejected_and_left_missing(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    gaps = sorted(w.state.session.gaps, key=lambda g: g.frames)
    w.table.select_many(gaps)
    fill(qtbot, w, "spline")
    gaps = [
        g for g in gaps if w.state.session.entry(g).candidate is not None and w.state.session.entry(g).candidate.quality
    ]
    qualities = sorted(w.state.session.entry(g).candidate.quality * w.state.fill_context().to_mm for g in gaps)
    limit = (qualities[0] + qualities[-1]) / 2
    gui_env.messages.clear()
    assert w.review.accept_better(limit)
    (_, title, text) = gui_env.messages[-1]
    accepted = [g for g in gaps if w.state.session.state(g) == ACCEPTED]
    assert title == "Accept all better than" and 0 < len(accepted) < len(gaps)
    assert text.startswith(f"Accepted {len(accepted)} fill") and f"below {limit:g} mm" in text
    assert w.state.session.label(accepted[0]) in text and "Left waiting for your decision" in text
    assert w.statusBar().currentMessage() == text.split("\n\n")[0]

    waiting = [g for g in gaps if w.state.session.state(g) != ACCEPTED]
    w.review.select_gap(waiting[0], whole_group=False)
    w.review.reject_one()
    assert w.state.session.state(waiting[0]) == REJECTED
    out = gui_env.tmp / "out.c3d"
    gui_env.messages.clear()
    assert w.exports.export_to(out) is not None
    (_, title, text) = gui_env.messages[-1]
    assert title == "Exported" and f"Wrote {len(accepted)} accepted fill" in text
    assert "Left missing in the exported file: 1 rejected gap" in text
    assert f"{w.state.session.label(waiting[0])} {w.state.session.frames_text(waiting[0])}" in text
    assert ("not accepted" in text) == (len(waiting) > 1) and "unfilled gaps (RBAC" in text  # the take's own gaps
    # the question before the export said so too
    assert "rejected ones" in gui_env.questions[-1][1] and "stay missing" in gui_env.questions[-1][1]


def test_the_window_paints_at_once_with_a_note_while_the_take_and_prior_load(
    qtbot, make_window, gui_env, cut_take, take_path
):
    w = make_window()
    w.priors.set_prior([str(take_path("85_02.c3d"))], check=False, remember=False)
    w.state.prior.pinned = True
    call = w.files.open_take(cut_take, background=True)
    assert w.busy.isVisible() and "Opening 01_01_cut.c3d" in w.busy.title.text()
    assert w.state.session is None  # not opened yet: the window answers meanwhile
    shot = w.grab()  # it paints: the note over the (empty) views
    assert not shot.isNull()
    qtbot.waitUntil(lambda: w.state.session is not None, timeout=60000)
    assert call is w.files.take_read.call
    if w.busy.isVisible():  # then the prior is read, and the note says so
        assert "Reading the prior 85_02.c3d" in w.busy.title.text()
        qtbot.waitUntil(lambda: not w.busy.isVisible(), timeout=60000)
    assert not w.busy.active and w.state.prior.paths is not None


def test_a_layout_usable_at_1024x700_that_restores_cleanly(qtbot, make_window, gui_env, cut_take):
    w = make_window(size=(1024, 700))
    assert w.files.open_take(cut_take), gui_env.messages
    qtbot.waitUntil(lambda: check_usable(w), timeout=10000)

    def large(w):
        no_empty_band(w)
        assert visible_rows(w) > 14

    resized(qtbot, w, 1600, 1000, large)
    resized(qtbot, w, 1024, 700, check_usable)
    resized(qtbot, w, 1600, 1000, no_empty_band)


@pytest.mark.slow
def test_a_first_use_hint_that_goes_away(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    hint = w.hint
    assert hint.isVisible() and "Select a gap" in hint.label.text() and "<b>F</b>" in hint.label.text()
    centre = w.split.mapFrom(w, hint.geometry().center())  # low in the central area, over the curves
    assert w.split.rect().contains(centre) and centre.y() > w.split.height() / 2
    g = w.state.session.gaps[0]
    w.review.select_gap(g, whole_group=False)
    fill(qtbot, w)
    assert hint.isVisible()  # a fill is not yet a decision
    w.review.accept_one()
    assert not hint.isVisible()
    assert w.settings.get(keys.HINT_DONE) is True
    w.close()
    w2 = make_window()
    assert w2.files.open_take(cut_take), gui_env.messages
    assert not w2.hint.isVisible()
    help_hint = next(a for a in w2.actions() if "first-use" in a.text())
    help_hint.trigger()  # Help brings it back; Got it sends it away
    assert w2.hint.isVisible()
    qtbot.mouseClick(w2.hint.close_btn, QtCore.Qt.LeftButton)
    assert not w2.hint.isVisible()


def _drop(target: QtWidgets.QWidget, paths: list[Path]) -> tuple[bool, bool]:
    """A drag entering ``target`` and a drop on it, as Qt delivers them; (entered, dropped) accepted."""
    mime = QtCore.QMimeData()
    mime.setUrls([QtCore.QUrl.fromLocalFile(str(p)) for p in paths])
    pos = QtCore.QPointF(target.width() / 2, target.height() / 2)
    enter = QtGui.QDragEnterEvent(pos.toPoint(), QtCore.Qt.CopyAction, mime, QtCore.Qt.LeftButton, QtCore.Qt.NoModifier)
    QtWidgets.QApplication.sendEvent(target, enter)
    if not enter.isAccepted():
        return False, False
    drop = QtGui.QDropEvent(pos, QtCore.Qt.CopyAction, mime, QtCore.Qt.LeftButton, QtCore.Qt.NoModifier)
    QtWidgets.QApplication.sendEvent(target, drop)
    return True, drop.isAccepted()


def test_drag_and_drop_of_c3d_files(qtbot, make_window, gui_env, cut_take, tmp_path):
    w = make_window()
    text = tmp_path / "notes.txt"
    text.write_text("not a take")
    assert _drop(w, [text]) == (False, False)  # only C3D files are taken
    assert w.state.session is None
    assert _drop(w.timeline.viewport(), [cut_take]) == (True, True)  # over the timeline, as a user drops it
    qtbot.waitUntil(lambda: w.state.session is not None, timeout=60000)
    assert w.state.take.path == Path(cut_take) and "01_01_cut" in w.windowTitle()
    # a bad file dropped says which and why, and the open take stays
    bad = tmp_path / "broken.c3d"
    bad.write_bytes(b"\x02P" + b"\x00" * 100)
    assert _drop(w.view3d, [bad]) == (True, True)  # or over the 3-D view
    qtbot.waitUntil(lambda: any(t == "Cannot open take" for _, t, _ in gui_env.messages), timeout=60000)
    assert "broken.c3d" in next(m for _, t, m in gui_env.messages if t == "Cannot open take")
    assert w.state.take.path == Path(cut_take)


def test_the_files_events_on_the_timeline(qtbot, make_window, gui_env, vendor_path):
    w = make_window()
    assert w.files.open_take(vendor_path("Qualisys.c3d")), gui_env.messages
    marks = w.event_marks
    assert len(marks.events) == 7 and len(marks.lines) == 7
    assert [e.text for e in marks.events][:4] == ["LHS", "RTO", "RHS", "LTO"]
    line = marks.lines[0]
    assert line.value() == marks.events[0].frame and line.scene() is w.timeline.scene()
    first = w.state.take.first_frame + marks.events[0].frame
    assert f"frame {first}" in line.toolTip() and "LHS" in line.toolTip()
    assert line.label is not None and line.label.toPlainText() == "LHS"
    assert w.files.open_take(vendor_path("Vicon.c3d")), gui_env.messages  # a take without events: none left over
    assert marks.lines == [] or all(ln.scene() is w.timeline.scene() for ln in marks.lines)
    assert len(marks.lines) == len(marks.events)
