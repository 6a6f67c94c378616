"""The CLI on real takes: two actors, frame numbers, metres, reports, exports (TRC read by OpenSim)."""

from __future__ import annotations

import csv
import json

import ezc3d
import numpy as np
import pytest

from conftest import TAKES, VENDORS, data_file
from helpers import run_cli as mocapfill
from helpers import write_with_gaps
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.review.session import ACCEPTED, REJECTED, Decide, History, SetCandidates
from mocapfill_gui.review.store import open_session


def _points(path):
    return np.transpose(ezc3d.c3d(str(path))["data"]["points"][:3], (2, 1, 0))


@pytest.mark.slow
def test_ambiguous_bare_label_is_a_usage_error(two_actors, tmp_path):
    path = two_actors[0]
    p = mocapfill("fill", path, "-o", tmp_path / "o.c3d", "--method", "linear", "--markers", "LWRA")
    assert p.returncode == 2 and "Ben:LWRA, Anna:LWRA" in p.stderr and not (tmp_path / "o.c3d").exists()
    p = mocapfill("gaps", path, "--subject", "Carl")
    assert p.returncode == 2 and "subjects: Ben, Anna" in p.stderr
    rows = json.loads(mocapfill("gaps", path, "--markers", "Ben:LWRA", "--json").stdout)
    assert [(r["marker"], r["subject"], r["first_frame"]) for r in rows] == [("Ben:LWRA", "Ben", 645)]
    rows = json.loads(mocapfill("gaps", path, "--subject", "Anna", "--json").stdout)
    assert len(rows) == 5 and {r["subject"] for r in rows} == {"Anna"}


@pytest.mark.slow
def test_two_actor_take_filled_from_the_prior_with_a_report(two_actors, tmp_path):
    path, hidden, truth = two_actors
    out, report = tmp_path / "clean.c3d", tmp_path / "report.json"
    prior = [data_file(TAKES, "85_02.c3d"), data_file(TAKES, "85_12.c3d")]
    p = mocapfill("fill", path, "-o", out, "--method", "prior", "--prior", *prior, "--report", report)
    assert p.returncode == 0, p.stderr
    assert "filled 10 of 10 gaps" in p.stdout  # stdout is a pipe here: the summary is printed anyway
    assert "Ben:LWRA 645..723" in p.stdout and "Anna:RWRA 645..723" in p.stdout
    doc = json.loads(report.read_text())
    assert doc["format"] == "mocapfill-fill-report" and doc["summary"]["written"] == 10
    asked = doc["settings"]  # what was asked for, to ask for it again
    assert asked["method"] == "prior" and asked["k"] == 32 and asked["w_skeleton"] == 10.0
    assert asked["prior"] == [str(q) for q in prior] and asked["self_prior"] is True
    assert {g["subject"] for g in doc["gaps"]} == {"Ben", "Anna"}
    for g in doc["gaps"]:
        assert g["written"] and g["reason"] is None and g["unit"] == "mm" and g["method"] == "prior"
        assert g["last_frame"] - g["first_frame"] + 1 == g["frames"] and g["first_frame"] == 100 + g["start_index"]
    back = _points(out)
    lo, hi = hidden["Ben"]
    take = load_take(path)
    for name in ("Ben:LWRA", "Anna:RWRA"):
        m = take.display_labels.index(name)
        err = np.linalg.norm(back[lo:hi, m] - truth[lo:hi, m], axis=1)
        assert np.isfinite(err).all() and np.sqrt(np.mean(err**2)) < 80.0


@pytest.mark.slow
def test_max_quality_leaves_poor_fills_missing_and_json_goes_to_stdout(shared_take, tmp_path):
    take = shared_take("85_02.c3d")
    i = take.canonical.index
    cut = write_with_gaps(take, [(i("LWRA"), 100, 220), (i("RKNE"), 400, 404)], tmp_path / "cut.c3d")
    out = tmp_path / "o.c3d"
    p = mocapfill("fill", cut, "-o", out, "--method", "linear", "--max-quality", "5mm", "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    by = {g["marker"]: g for g in doc["gaps"]}
    assert not by["LWRA"]["written"] and "worse than --max-quality 5.0 mm" in by["LWRA"]["reason"]
    # the upper end of each fill's 80 % range is what the limit is held against
    assert by["LWRA"]["error_range"]["high"] > 5.0
    assert by["RKNE"]["written"] == (by["RKNE"]["error_range"]["high"] <= 5.0)
    assert "left missing as they may err more than --max-quality 5 mm" in p.stderr
    back = _points(out)
    assert np.isnan(back[100:220, i("LWRA")]).all()
    assert np.isfinite(back[400:404, i("RKNE")]).all() == by["RKNE"]["written"]
    bad = mocapfill("fill", cut, "-o", tmp_path / "x.c3d", "--max-quality", "-3")
    assert bad.returncode == 2 and "--max-quality" in bad.stderr


def test_metres_take_reports_millimetres(shared_take, tmp_path):
    """FP_Type1.c3d is in metres: errors read in mm, never "0.0 m"."""
    take = shared_take("FP_Type1.c3d", VENDORS)
    cut = write_with_gaps(take, [(0, 200, 230)], tmp_path / "m.c3d")
    p = mocapfill("fill", cut, "-o", tmp_path / "o.c3d", "--method", "rigid", "--json")
    assert p.returncode == 0, p.stderr
    (g,) = [g for g in json.loads(p.stdout)["gaps"] if g["start_index"] == 200]
    cut_take = load_take(cut)
    (o,) = fill_gaps(FillContext.from_take(cut_take), find_gaps(cut_take.positions).gaps[:1], FillOptions("rigid"))
    assert cut_take.units == "m" and g["unit"] == "mm"
    assert g["quality"] == pytest.approx(1000 * o.quality, abs=1e-3)  # the engine's metres, read as mm
    assert g["error_range"]["high"] == pytest.approx(1000 * o.error_range.marker.high, abs=1e-3)
    shown = mocapfill("fill", cut, "-o", tmp_path / "p.c3d", "--method", "rigid").stdout
    assert f"error {o.error_range.marker.text(1000.0, 1)} mm" in shown  # the range, in mm


@pytest.mark.slow
def test_qualisys_frame_numbers_start_at_705(shared_take, tmp_path):
    take = shared_take("Qualisys.c3d", VENDORS)
    cut = write_with_gaps(take, [(3, 0, 10), (7, 100, 150)], tmp_path / "q.c3d")
    rows = json.loads(mocapfill("gaps", cut, "--json").stdout)
    assert take.first_frame == 705
    assert [(r["first_frame"], r["last_frame"], r["start_index"]) for r in rows] == [(705, 714, 0), (805, 854, 100)]
    table = mocapfill("gaps", cut).stdout
    assert "340 frames (705..1044)" in table and "frames 805..854 (50 frames" in table
    fill = mocapfill("fill", cut, "-o", tmp_path / "o.c3d", "--method", "linear").stdout
    assert f"{take.display_labels[7]} 805..854" in fill


def _reviewed(path):
    """A review of the two-actor take: Ben's arm accepted (linear), Anna's wrist rejected."""
    take = load_take(path)
    session, store, _, _ = open_session(take)
    ctx = FillContext.from_take(take)
    fills = fill_gaps(ctx, session.gaps, FillOptions(method="linear"))
    h = History(session)
    h.push(SetCandidates(session, fills))
    ben = [g for g in session.gaps if session.subject(g) == "Ben"]
    anna_wrist = [g for g in session.gaps if session.label(g) == "Anna:RWRA"]
    h.push(Decide(session, ben, ACCEPTED))
    h.push(Decide(session, anna_wrist, REJECTED))
    return take, session, store, ben, anna_wrist


@pytest.mark.slow
def test_export_reads_the_review_and_writes_trc_csv_c3d(two_actors, tmp_path):
    src = tmp_path / "take.c3d"
    src.write_bytes(two_actors[0].read_bytes())
    take, session, store, ben, anna_wrist = _reviewed(src)
    before = store.json_path.read_bytes()
    trc, csv_path, c3d = tmp_path / "o.trc", tmp_path / "o.csv", tmp_path / "o.c3d"
    p = mocapfill("export", src, "--trc", trc, "--csv", csv_path, "--c3d", c3d)
    assert p.returncode == 0, p.stderr
    assert "5 accepted fills are exported" in p.stdout and "1 rejected" in p.stdout
    assert store.json_path.read_bytes() == before  # the review is only read
    m_ben = ben[0].marker
    g = ben[0]
    accepted = session.entry(g).candidate.values
    osim = pytest.importorskip("opensim", reason="OpenSim (the TRC oracle) is not installed")
    table = osim.TimeSeriesTableVec3(str(trc))
    assert table.getNumRows() == take.n_frames and table.getNumColumns() == 82
    assert table.getTableMetaDataAsString("Units") == "mm"
    col = table.getDependentColumn(take.display_labels[m_ben])
    got = np.array([[col[i][0], col[i][1], col[i][2]] for i in range(g.start, g.stop)])
    np.testing.assert_allclose(got, accepted, atol=1e-5)
    wrist = anna_wrist[0]
    col = table.getDependentColumn("Anna:RWRA")
    assert all(np.isnan(col[i][0]) for i in range(wrist.start, wrist.stop))  # rejected: stays missing
    times = table.getIndependentColumn()
    assert times[0] == 0.0 and times[1] == pytest.approx(1 / 120, abs=1e-6)
    rows = list(csv.reader(csv_path.open()))
    assert rows[0][:3] == ["frame", "index", "time_s"] and rows[1][0] == "100" and len(rows) == take.n_frames + 1
    assert np.isfinite(_points(c3d)[g.start : g.stop, m_ben]).all()
    assert np.isnan(_points(c3d)[wrist.start : wrist.stop, wrist.marker]).all()
    # one actor for an OpenSim model: plain marker names
    one = tmp_path / "ben.trc"
    assert mocapfill("export", src, "--trc", one, "--subject", "Ben").returncode == 0
    table = osim.TimeSeriesTableVec3(str(one))
    assert table.getNumColumns() == 41 and "LWRA" in list(table.getColumnLabels())
    again = mocapfill("export", src, "--trc", one)
    assert again.returncode == 1 and "already exists" in again.stderr


def test_export_without_a_review_or_an_output(take_path, tmp_path):
    src = tmp_path / "t.c3d"
    src.write_bytes(take_path("85_02.c3d").read_bytes())
    assert mocapfill("export", src).returncode == 2
    p = mocapfill("export", src, "--csv", tmp_path / "o.csv")
    assert p.returncode == 0 and "no review found" in p.stdout
    assert not (tmp_path / "t.c3d.mocapfill").exists()
    assert len(find_gaps(load_take(src).positions).gaps) == 0
