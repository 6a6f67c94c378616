"""Error ranges: the conformal machinery on data whose answer is known, the shipped table on real
fills, a lab's own table learned by ``mocapfill calibrate``, and the range carried through the
fill report, ``--max-quality`` and the review's autosave."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from helpers import run_cli, write_with_gaps
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import BODY_PARTS, FillContext, FillOptions, GapFill, cut_markers, fill_gaps, labelled_only
from mocapfill_gui.engine.ranges.collect import Record, RecordFile
from mocapfill_gui.engine.ranges.error_range import ErrorRange, FillRange
from mocapfill_gui.engine.ranges.features import FillFacts, chord_bow
from mocapfill_gui.engine.ranges.judge import judge_table, summarise
from mocapfill_gui.engine.ranges.learn import examples, learn_table
from mocapfill_gui.engine.ranges.model import TableError, quantile_pair, read_table, shipped_table


def _facts(estimate, seconds=1.0, size=1, group_estimate=None, tests=(), mobility=1.0, chord=None, method="linear"):
    return FillFacts(
        method=method,
        chosen=method,
        seconds=seconds,
        reach_s=seconds / 2,
        one_sided=False,
        group_size=size,
        group_seconds=seconds,
        estimate=estimate,
        group_estimate=estimate if group_estimate is None else group_estimate,
        tests=tuple(tests),
        k=None,
        mobility=mobility,
        local_speed=mobility,
        to_mm=1.0,
        chord=chord,
    )


def _synthetic(actor: str, n: int, rng, sigma=0.4, bias=1.0) -> list[Record]:
    """Lone gaps whose true error is the estimate x a log-normal factor (sd ``sigma``), and
    arms of 7 markers whose members err in proportion to how much they move."""
    out = []
    for i in range(n):
        est = float(np.exp(rng.uniform(0, 4)))
        true = est * bias * float(np.exp(rng.normal(0, sigma)))
        out.append(Record(_facts(est), true, actor, "one marker 1 s", f"{actor}/lone/{i}", f"g{i}", "M", 120, 0))
    for i in range(n // 4):
        group_est = float(np.exp(rng.uniform(2, 5)))
        group_true = group_est * bias * float(np.exp(rng.normal(0, sigma)))
        mob = np.linspace(0.5, 2.0, 7)  # shoulder ... finger
        share = mob / np.sqrt(np.mean(mob**2))
        for j, m in enumerate(mob):
            f = _facts(group_est, size=7, group_estimate=group_est, mobility=float(m))  # every member says the same
            true = group_true * share[j] * float(np.exp(rng.normal(0, 0.1)))
            out.append(Record(f, true, actor, "left arm 1 s", f"{actor}/arm/{i}", f"a{i}", f"M{j}", 120, 0))
    return out


def test_conformal_quantiles_hold_the_stated_share_of_new_draws():
    rng = np.random.default_rng(1)
    lo, mid, hi = quantile_pair(rng.normal(0, 1, 3000), 0.8)
    new = rng.normal(0, 1, 20000)
    assert 0.77 <= np.mean((new >= lo) & (new <= hi)) <= 0.83
    assert lo < mid < hi and abs(mid) < 0.1
    assert quantile_pair([1.0, 2.0, 3.0], 0.8) == (1.0, 2.0, 3.0)  # too few for the tails: the extremes


def test_a_table_learned_leave_one_actor_out_is_honest_on_a_new_actor_and_per_marker():
    rng = np.random.default_rng(7)
    train = [r for a, b in (("a", 0.9), ("b", 1.0), ("c", 1.1)) for r in _synthetic(a, 240, rng, bias=b)]
    new = _synthetic("d", 400, rng, bias=1.0)
    table = learn_table(train)
    judged = judge_table(table, examples(new))
    lone = summarise(judged, lambda j: j.example.subject.level == "gap")
    assert lone is not None and 0.72 <= lone.inside <= 0.9
    # the width follows the scatter: exp(2 x 1.28 x 0.4) = 2.8 for this log-normal, plus the actors' bias
    assert 2.4 <= lone.ratio <= 4.0
    members = [j for j in judged if j.example.subject.level == "member"]
    assert 0.72 <= np.mean([j.inside for j in members]) <= 0.95
    # every member said the same estimate: the range follows how much the marker moves, not the group's share
    finger = np.median(
        [j.range.centre / j.example.subject.group.estimate for j in members if j.example.subject.mobility == 2.0]
    )
    shoulder = np.median(
        [j.range.centre / j.example.subject.group.estimate for j in members if j.example.subject.mobility == 0.5]
    )
    assert finger > 2.5 * shoulder


def test_a_table_is_saved_and_read_back_and_a_bad_one_is_refused_by_name(tmp_path):
    rng = np.random.default_rng(3)
    table = learn_table([r for a in "abc" for r in _synthetic(a, 80, rng)])
    path = tmp_path / "lab.json"
    table.save(path)
    back = read_table(path)
    assert back.models.keys() == table.models.keys()
    assert back.models["linear", "gap"].cells[0].coef == pytest.approx(
        table.models["linear", "gap"].cells[0].coef, abs=1e-6
    )
    for text in ("not json", json.dumps({"format": "other"}), json.dumps({"format": "mocapfill-calibration"})):
        path.write_text(text)
        with pytest.raises(TableError, match=r"lab\.json"):
            read_table(path)


def test_a_range_is_read_back_as_stored_and_nonsense_is_no_range():
    r = ErrorRange(12.0, 7.0, 20.0, "4 hold-out tests near the gap, 37 similar gaps in the calibration", 4, 37)
    fr = FillRange(r, ErrorRange(15.0, 9.0, 30.0, "", 4, 12), 7)
    assert FillRange.from_dict(json.loads(json.dumps(fr.as_dict()))) == fr
    assert r.text() == "12, 7–20" and r.scaled(0.1).high == pytest.approx(2.0)
    assert ErrorRange.from_dict({"centre": 1.0, "low": 2.0, "high": 3.0}) is None  # out of order
    assert FillRange.from_dict({"marker": "12 mm"}) is None and FillRange.from_dict(None) is None


def test_the_chord_bow_is_what_a_steady_turn_bows_off_the_chord():
    t = np.arange(40.0)
    path = np.stack([t, 0.05 * (t - 20) ** 2, np.zeros_like(t)], axis=1)  # a parabola: velocity turns steadily
    gap = Gap(0, 15, 25)
    column = path.copy()
    column[15:25] = np.nan
    bow = chord_bow(column, gap)
    chord = path[14] + (path[25] - path[14]) * ((np.arange(15, 25) - 14) / 11)[:, None]
    assert bow == pytest.approx(np.max(np.linalg.norm(path[15:25] - chord, axis=1)), rel=0.25)
    column[:15] = np.nan
    assert chord_bow(column, Gap(0, 0, 25)) is None  # the take's start: no border before to measure on


@pytest.fixture(scope="module")
def arms_cut():
    from conftest import TAKES
    from mocapfill_gui.core.take import load_take

    ctx = labelled_only(FillContext.from_take(load_take(TAKES / "01_01.c3d")))
    return cut_markers(ctx, BODY_PARTS["left arm"], 2.0, np.random.default_rng(5))


def test_every_fill_states_a_range_from_the_shipped_table_its_group_one_for_the_whole(arms_cut):
    assert shipped_table() is not None
    outs = fill_gaps(arms_cut.ctx, arms_cut.gaps, FillOptions(method="spline"))
    fills = [o for o in outs if isinstance(o, GapFill)]
    assert len(fills) == 7
    groups = {o.error_range.group for o in fills}
    assert len(groups) == 1 and None not in groups
    g = groups.pop()
    assert g.low <= g.centre <= g.high and "in the calibration" in g.basis and "near the group" in g.basis
    for o in fills:
        r = o.error_range.marker
        assert o.error_range.group_size == 7 and r.low <= r.centre <= r.high and r.similar > 0
    by = {arms_cut.ctx.labels[o.gap.marker]: o.error_range.marker for o in fills}
    assert len({round(r.centre, 6) for r in by.values()}) > 1  # each marker its own, not a share of the group's


def test_a_lone_gap_gets_a_range_and_the_table_names_what_it_rests_on(arms_cut):
    lone = [g for g in arms_cut.gaps if arms_cut.ctx.labels[g.marker] == "LWRA"]
    (o,) = fill_gaps(arms_cut.ctx, lone, FillOptions(method="linear"))
    assert o.error_range is not None and o.error_range.group is None
    assert o.error_range.marker.basis.startswith(f"{o.error_range.marker.tests} hold-out tests near the gap, ")


def _cut(shared_take, tmp_path, name="85_02.c3d"):
    take = shared_take(name)
    i = take.canonical.index
    arm = [(i(m), 300, 420) for m in BODY_PARTS["left arm"]]
    return write_with_gaps(take, [*arm, (i("RKNE"), 600, 604)], tmp_path / "cut.c3d")


def test_the_fill_report_carries_each_range_and_max_quality_decides_a_group_as_one(shared_take, tmp_path):
    cut = _cut(shared_take, tmp_path)
    p = run_cli("fill", cut, "-o", tmp_path / "o.c3d", "--method", "linear", "--json")
    assert p.returncode == 0, p.stderr
    gaps = json.loads(p.stdout)["gaps"]
    arm = [g for g in gaps if g["group_size"] == 7]
    assert len(arm) == 7 and all(g["group_range"] == arm[0]["group_range"] for g in arm)
    r = arm[0]["group_range"]
    assert r["low"] <= r["centre"] <= r["high"] and r["basis"]
    knee = next(g for g in gaps if g["marker"].endswith("RKNE"))
    assert knee["group_range"] is None and knee["error_range"]["high"] >= knee["error_range"]["low"]
    # a limit between the lowest and the highest member's upper end: the arm still goes in or out whole
    highs = sorted(g["error_range"]["high"] for g in arm)
    limit = (highs[0] + highs[-1]) / 2
    q = run_cli("fill", cut, "-o", tmp_path / "q.c3d", "--method", "linear", "--max-quality", f"{limit}mm", "--json")
    doc = json.loads(q.stdout)
    written = {g["written"] for g in doc["gaps"] if g["group_size"] == 7}
    assert len(written) == 1 and written == {r["high"] <= limit}
    assert "upper end" in doc["max_quality_compares"]
    knee = next(g for g in doc["gaps"] if g["marker"].endswith("RKNE"))
    assert knee["written"] == (knee["error_range"]["high"] <= limit)


@pytest.mark.slow
def test_a_lab_learns_its_own_table_and_fills_use_it(shared_take, take_path, tmp_path):
    records = tmp_path / "records.jsonl"
    table = tmp_path / "lab.json"
    takes = [take_path("85_02.c3d"), take_path("01_01.c3d")]
    args = ["--methods", "linear", "spline", "--cases", "1", "--records", records, "-o", table]
    p = run_cli("calibrate", *takes, *args)
    assert p.returncode == 0, p.stderr
    assert "leave-one-actor-out" in p.stdout and table.exists()
    lab = read_table(table)
    assert {m for m, _ in lab.models} == {"linear", "spline"}
    assert RecordFile(records).records  # kept for a re-learn without refilling
    again = run_cli("calibrate", "--records", records, "-o", table, "--overwrite")
    assert again.returncode == 0, again.stderr
    cut = _cut(shared_take, tmp_path)
    f = run_cli("fill", cut, "-o", tmp_path / "o.c3d", "--method", "linear", "--calibration", table, "--json")
    assert f.returncode == 0, f.stderr
    knee = next(g for g in json.loads(f.stdout)["gaps"] if g["marker"].endswith("RKNE"))
    assert knee["error_range"] is not None
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    b = run_cli("fill", cut, "-o", tmp_path / "b.c3d", "--calibration", bad)
    assert b.returncode == 1 and "bad.json" in b.stderr and "calibration table" in b.stderr
    one = run_cli("calibrate", takes[0], "-o", tmp_path / "one.json", "--methods", "linear", "--actor-from", "folder")
    assert one.returncode == 2 and "two actors" in one.stderr


def test_the_review_autosave_keeps_the_range_and_an_older_review_opens_without(shared_take, tmp_path, isolated_data):
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.review.session import SetCandidates
    from mocapfill_gui.review.store import open_session

    cut = _cut(shared_take, tmp_path)
    take = load_take(cut)
    ctx = FillContext.from_take(take)
    gaps = find_gaps(take.positions).gaps
    outs = [o for o in fill_gaps(ctx, gaps, FillOptions(method="linear")) if isinstance(o, GapFill)]
    assert all(o.error_range is not None for o in outs)
    session, store, _, _ = open_session(take)
    session.execute(SetCandidates(session, outs))
    store.save(session)
    store.close()
    again, store2, _, _ = open_session(take)
    got = {g: e.candidate.error_range for g, e in again.entries.items() if e.candidate is not None}
    assert got == {o.gap: o.error_range for o in outs}
    store2.close()
    doc = json.loads(store2.json_path.read_text())
    assert doc["version"] == 6
    doc["version"] = 5  # a review saved before ranges (format 5: fixes and findings, no ranges)
    for rec in doc["gaps"].values():
        rec.pop("error_range", None)
    store2.json_path.write_text(json.dumps(doc))
    old, store3, _, _ = open_session(take)
    assert all(e.candidate is not None and e.candidate.error_range is None for e in old.entries.values())
    assert not math.isnan(sum(e.candidate.quality for e in old.entries.values()))
    store3.close()
