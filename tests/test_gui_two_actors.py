"""Two actors in the review window: grouped rows, a subject filter, both arms filled from the
prior and exported (C3D and TRC); a metres take in mm; a prior of another marker set in one line."""

from __future__ import annotations

import json

import ezc3d
import numpy as np
import pytest

from conftest import TAKES, VENDORS, data_file
from gui_helpers import fill, save_shot
from mocapfill_gui.gui import dialogs
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE

pytestmark = pytest.mark.gui


@pytest.fixture
def two_actor_copy(two_actors, tmp_path):
    src = tmp_path / "takes" / "ben_and_anna.c3d"
    src.parent.mkdir()
    src.write_bytes(two_actors[0].read_bytes())
    return src, two_actors[1], two_actors[2]


@pytest.mark.slow
def test_two_actors_reviewed_and_exported_end_to_end(qtbot, make_window, gui_env, two_actor_copy, monkeypatch):
    path, hidden, truth = two_actor_copy
    w = make_window(size=(1600, 1000))
    assert w.files.open_take(path), gui_env.messages
    tl = w.timeline
    assert tl.row_labels[:2] == ["Ben:C7", "Ben:CLAV"] and tl.row_labels[41] == "Anna:C7"
    assert len(tl._bands) == 2 and w.table.subject_box.isVisible()
    assert [i.subject for i in w.view3d.name_items] == ["Ben", "Anna"]
    assert len({tuple(c) for c in w.view3d.subject_rgba.tolist()}) == 2
    assert not any(w.state.take.subject_of[a] != w.state.take.subject_of[b] for a, b in w.view3d.sticks)
    # the subject filter: table and timeline show one actor
    w.table.set_subject("Anna")
    shown = w.table.visible_gaps()  # Anna's five forearm gaps: one group row that expands
    assert len(shown) == 5 and {w.state.session.subject(g) for g in shown} == {"Anna"}
    assert tl.row_labels[0] == "Anna:C7" and len(tl.row_labels) == 41
    assert all(w.state.session.subject(g) == "Anna" for g in w.table.visible_gaps())
    w.table.set_subject(None)
    assert len(w.table.visible_gaps()) == 10 and w.table.proxy.rowCount() == 2 and len(tl.row_labels) == 82
    # frames as the file numbers them (the take starts at frame 100)
    g = w.state.selected
    assert f"{100 + g.start}..{100 + g.stop - 1}" in w.curves.plots[0].titleLabel.text
    prior = [str(data_file(TAKES, "85_02.c3d")), str(data_file(TAKES, "85_12.c3d"))]
    with qtbot.waitSignal(w.prior_checked, timeout=120000) as checked:
        w.priors.set_prior(prior)
    assert checked.args == [True]
    w.fill_panel.method.setCurrentText("prior")
    for subject in ("Ben", "Anna"):
        arm = [g for g in w.state.session.gaps if w.state.session.subject(g) == subject]
        w.table.select_many(arm)
        w.state.selected = arm[0]
        with qtbot.waitSignal(w.fill_done, timeout=300000):
            w.fill_flow.request_fill(arm)
        assert all(w.state.session.state(g) == CANDIDATE for g in arm)
        w.table.select_many(arm)
        assert w.review.accept()
    assert all(w.state.session.state(g) == ACCEPTED for g in w.state.session.gaps)
    w.review.select_gap(next(g for g in w.state.session.gaps if w.state.session.label(g) == "Anna:RWRA"))
    w.playback.seek(hidden["Anna"][0] + 30)
    assert w.view3d.neighbour_count > 0
    shot = save_shot(w, "two_actors.png")
    assert shot.exists()
    out = gui_env.tmp / "clean.c3d"
    assert w.exports.export_to(out) is not None
    back = np.transpose(ezc3d.c3d(str(out))["data"]["points"][:3], (2, 1, 0))
    lo, hi = hidden["Ben"]
    for name in ("Ben:LWRA", "Anna:RWRA"):
        m = w.state.take.display_labels.index(name)
        err = np.linalg.norm(back[lo:hi, m] - truth[lo:hi, m], axis=1)
        assert np.isfinite(err).all() and np.sqrt(np.mean(err**2)) < 80.0
    # File > Export as TRC, Ben only, for an OpenSim model
    trc = gui_env.tmp / "ben.trc"
    monkeypatch.setattr(dialogs, "choose", lambda *a, **k: "Ben")
    monkeypatch.setattr(dialogs, "choose_save_file", lambda *a, **k: str(trc))
    w.exports.export_text_dialog("trc")
    assert trc.exists() and "Exported" == gui_env.messages[-1][1]
    lines = trc.read_text().splitlines()
    assert lines[2].split("\t")[3] == "41" and "\tLWRA\t" in lines[3] and lines[6].startswith("100\t")


def test_metres_take_shows_mm_and_scales_the_threshold(qtbot, make_window, gui_env, shared_take, tmp_path):
    from helpers import write_with_gaps

    take = shared_take("FP_Type1.c3d", VENDORS)
    cut = write_with_gaps(take, [(0, 200, 230), (5, 300, 340)], tmp_path / "m.c3d")
    w = make_window()
    assert w.files.open_take(cut)
    assert w.state.take.units == "m" and w.table.threshold.suffix() == " mm" and w.table.threshold.value() == 5.0
    g = w.state.session.gaps[0]
    w.review.select_gap(g)
    fill(qtbot, w, "rigid")
    c = w.state.session.entry(g).candidate
    shown = w.table.model.data(w.table.model.index(w.table.model.rows[g], 5))
    assert shown == c.error_range.marker.short(1000.0)  # metres in the file, millimetres on screen
    assert "mm" in w.curves.plots[0].titleLabel.text and "(mm)" in w.curves.plots[0].getAxis("left").labelText
    w.table.threshold.setValue(1000 * c.error_range.marker.high + 0.5)
    assert w.review.accept_better(w.table.threshold.value())
    assert w.state.session.state(g) == ACCEPTED and "mm" in w.undo_stack.undoText()


@pytest.mark.slow
def test_prior_of_another_marker_set_is_one_line_and_remembered_per_set(
    qtbot,
    make_window,
    gui_env,
    take_path,
    vendor_path,
    tmp_path,
    monkeypatch,
):
    cmu = tmp_path / "cmu"
    cmu.mkdir()
    for name in ("85_02.c3d", "HDM_mm_01-02_03_120.c3d"):
        (cmu / name).write_bytes(take_path(name).read_bytes())
    vicon = tmp_path / "vicon"
    vicon.mkdir()
    (vicon / "a.c3d").write_bytes(vendor_path("Vicon_25Hz_upper_body.c3d").read_bytes())
    (vicon / "b.c3d").write_bytes(vendor_path("Vicon_25Hz_upper_body.c3d").read_bytes())
    w = make_window()
    assert w.files.open_take(cmu / "85_02.c3d")
    with qtbot.waitSignal(w.prior_checked, timeout=60000):
        w.priors.set_prior([str(cmu / "HDM_mm_01-02_03_120.c3d")])
    assert w.state.prior.paths and not w.fill_panel.prior_note.isVisible()
    n = len(gui_env.messages)
    for _ in range(2):  # every open of another marker set: one line, no dialog
        assert w.files.open_take(vicon / "a.c3d")
        assert w.state.prior.paths is None and len(gui_env.messages) == n
        note = w.fill_panel.prior_note.text()
        assert "this database uses the CMU 41-marker set; this take shares 16 of its 41 markers" in note
        assert note in w.statusBar().currentMessage()
        assert w.fill_panel.build_here_btn.isVisible() and "(1 takes)" in w.fill_panel.build_here_btn.text()
    assert w.files.open_take(cmu / "85_02.c3d")  # back to the CMU set: its prior comes back
    assert w.state.prior.paths == [str(cmu / "HDM_mm_01-02_03_120.c3d")] and not w.fill_panel.prior_note.isVisible()
    # a prior built from the Vicon take's folder serves it, and is remembered for that set
    assert w.files.open_take(vicon / "a.c3d")
    db = tmp_path / "vicon_prior"
    monkeypatch.setattr(dialogs, "choose_save_file", lambda *a, **k: str(db))
    with qtbot.waitSignal(w.prior_checked, timeout=120000) as checked:
        w.priors.build_prior_here()
    assert checked.args == [True] and w.state.prior.paths == [str(db)]
    assert json.loads((db / "manifest.json").read_text())["labels"]
    assert w.files.open_take(cmu / "85_02.c3d") and w.state.prior.paths == [str(cmu / "HDM_mm_01-02_03_120.c3d")]
    assert w.files.open_take(vicon / "a.c3d") and w.state.prior.paths == [str(db)]


def _renamed_copy(take, out):
    """``take`` written again with every label renamed (LWRA -> l_wra): same markers, other names."""
    labels = [f"{c[0]}_{c[1:]}".lower() for c in take.canonical]
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(take.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.ones((4, take.n_markers, take.n_frames))
    pts[:3] = np.transpose(take.positions, (2, 1, 0))
    pts[:3, take.canonical.index("LWRA"), 300:420] = np.nan
    c["data"]["points"] = pts
    c.write(str(out))
    return out


@pytest.mark.slow
def test_label_map_lets_a_cmu_prior_serve_renamed_labels(
    qtbot, make_window, gui_env, shared_take, take_path, tmp_path, monkeypatch
):
    from mocapfill_gui.gui.panels.label_map_dialog import LabelMapDialog

    renamed = _renamed_copy(shared_take("85_02.c3d"), tmp_path / "renamed.c3d")
    w = make_window()
    assert w.files.open_take(renamed)
    prior = [str(take_path("HDM_mm_01-02_03_120.c3d"))]
    with qtbot.waitSignal(w.prior_checked, timeout=60000) as checked:
        w.priors.set_prior(prior)
    assert checked.args == [False] and "the take shares 0 of its markers" in w.fill_panel.prior_note.text()

    def accept_suggestions(dlg: LabelMapDialog) -> bool:
        dlg.suggest()
        assert "41 of the database's 41 markers are matched" in dlg.note.text()
        return True

    monkeypatch.setattr(dialogs, "run_dialog", accept_suggestions)
    with qtbot.waitSignal(w.prior_checked, timeout=60000) as checked:
        assert w.priors.edit_label_map()
    assert checked.args == [True] and w.state.prior.paths == prior and len(w.state.prior.label_map) == 41
    assert ("l_wra", "LWRA") in w.state.prior.label_map and w.fill_panel.options(
        w.state.prior.paths, w.state.prior.label_map
    ).label_map == w.state.prior.label_map
    w.review.select_gap(w.state.session.gaps[0])
    outcomes = fill(qtbot, w, "prior", timeout=120000)
    assert outcomes[0].method == "prior" and "HDM" in " ".join(outcomes[0].neighbours.sources)
