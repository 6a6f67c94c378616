"""A fill carries the local tests behind its quality ("show the evidence"): auto's test
rounds for the method it chose, a classic fill's hold-outs; kept through autosave and reopen."""

from __future__ import annotations

import json
import re
import zipfile
from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, ClassicTuning, Evidence, FillContext, FillOptions, GapFill, LocalTest
from mocapfill_gui.engine.classic.quality import HOLDOUT_SCALE
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_markers, labelled_only
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.session import History, ReviewSession, SetCandidates
from mocapfill_gui.review.store import ReviewStore

CLASSIC = ("rigid", "pattern", "spline", "linear")
# the classic methods as auto runs them: its rigid candidate is the best donor set alone (auto/choice.py)
AUTO_CLASSIC = ClassicTuning(rigid_sets=1)


@pytest.fixture(scope="module")
def take_ctx():
    from conftest import TAKES, data_file

    return labelled_only(FillContext.from_take(load_take(data_file(TAKES, "01_01.c3d"))))


@pytest.fixture(scope="module")
def wrist(take_ctx):
    """01_01 with LWRA hidden for 1 s, as the accuracy benchmark cuts it."""
    return cut_markers(take_ctx, ("LWRA",), 1.0, np.random.default_rng(1))


def _hidden(ctx: FillContext, t: Gap) -> FillContext:
    pos = ctx.positions.copy()
    pos[t.start : t.stop, t.marker] = np.nan
    return replace(ctx, positions=pos)


def _round(test: LocalTest) -> int:
    m = re.match(r"round (\d+):", test.where)
    assert m, test.where
    return int(m.group(1)) - 1


def test_auto_keeps_the_chosen_methods_test_fills_and_their_errors_make_its_score(wrist):
    options = FillOptions(method="auto", auto=AutoTuning(candidates=CLASSIC, average=False))
    (fill,) = fill_gaps(wrist.ctx, wrist.gaps, options)
    assert isinstance(fill, GapFill) and fill.method.startswith("auto:")
    chosen = fill.ref.chosen
    ev = fill.evidence
    assert ev is not None and ev.method == chosen and ev.note == ""
    rounds = [e for e in fill.auto.of(chosen).tests if e is not None]
    assert 2 <= len(ev.tests) == len(rounds) <= 4
    for t in ev.tests:
        gap = Gap(fill.gap.marker, t.start, t.stop)
        assert t.stop - t.start <= fill.gap.frames and (gap.stop <= fill.gap.start or gap.start >= fill.gap.stop)
        assert t.values.dtype == np.float32 and t.values.shape == (gap.frames, 3)
        # exactly what the chosen method makes of that stretch hidden in the take
        again_opts = FillOptions(method=chosen, values_only=True, classic=AUTO_CLASSIC)
        (again,) = fill_gaps(_hidden(wrist.ctx, gap), [gap], again_opts)
        assert np.array_equal(t.values, again.values.astype(np.float32))
        truth = wrist.ctx.positions[t.start : t.stop, gap.marker]
        assert np.isfinite(truth).all()  # visible data: the real trajectory is there to compare with
        assert t.error == pytest.approx(float(np.sqrt(((again.values - truth) ** 2).sum() / gap.frames)), rel=1e-12)
        assert round(t.error, 2) == fill.auto.of(chosen).tests[_round(t)]
    # auto's score for this gap: the mean of these test errors and the method's own estimate
    (own,) = fill_gaps(wrist.ctx, wrist.gaps, FillOptions(method=chosen, classic=AUTO_CLASSIC))
    assert fill.quality == pytest.approx(np.mean([t.error for t in ev.tests] + [own.quality]), rel=1e-9)


def test_a_classic_hold_out_estimate_keeps_its_tests_and_rigid_none(wrist):
    (fill,) = fill_gaps(wrist.ctx, wrist.gaps, FillOptions(method="pattern"))
    ev = fill.evidence
    assert ev is not None and ev.method.startswith("pattern from ") and len(ev.tests) >= 3
    rms = float(np.sqrt(np.mean([t.error**2 for t in ev.tests])))
    assert fill.quality == pytest.approx(HOLDOUT_SCALE * rms, rel=1e-9)  # as calibrated (classic/quality.py)
    t = ev.tests[0]
    gap = Gap(fill.gap.marker, t.start, t.stop)
    (again,) = fill_gaps(_hidden(wrist.ctx, gap), [gap], FillOptions(method="pattern", donors=fill.donors))
    assert np.allclose(t.values, again.values, atol=1e-3)
    (rigid,) = fill_gaps(wrist.ctx, wrist.gaps, FillOptions(method="rigid"))
    assert rigid.evidence is None  # its estimate is a fit scatter, not a local test


def _session() -> ReviewSession:
    return ReviewSession("/nowhere/take.c3d", "b" * 64, [Gap(0, 40, 70), Gap(1, 10, 20)], ["M0", "M1"], 200, 100.0)


def _with_evidence(g: Gap) -> GapFill:
    tests = (
        LocalTest(90, 120, np.full((30, 3), 1.5, np.float32), 2.25, "round 2: after the gap"),
        LocalTest(5, 25, np.arange(60, dtype=np.float32).reshape(20, 3), 0.5, "round 1: before the gap"),
    )
    made = MethodRef.of("pattern", Family.CLASSIC).chosen_by("auto")
    return GapFill(g, np.zeros((g.frames, 3)), made, quality=1.0, evidence=Evidence("pattern", tests))


@pytest.mark.usefixtures("isolated_data")
def test_evidence_survives_autosave_and_reopen_and_old_autosaves_open_without_it(tmp_path):
    s = _session()
    s.autosave = ReviewStore(tmp_path, s.sha256).save
    why = Evidence("prior", (), "prior was not tested")
    untested = GapFill(s.gaps[1], np.ones((10, 3)), MethodRef.of("prior", Family.PRIOR).chosen_by("auto"), evidence=why)
    History(s).push(SetCandidates(s, [_with_evidence(s.gaps[0]), untested]))
    back = _session()
    assert ReviewStore(tmp_path, s.sha256).load_into(back) == 2
    ev = back.entry(s.gaps[0]).candidate.evidence
    want = _with_evidence(s.gaps[0]).evidence
    assert ev is not None and ev.method == "pattern" and len(ev.tests) == 2
    for a, b in zip(ev.tests, want.tests):
        assert (a.start, a.stop, a.error, a.where) == (b.start, b.stop, b.error, b.where)
        assert a.values.dtype == np.float32 and np.array_equal(a.values, b.values)
    kept = back.entry(s.gaps[1]).candidate.evidence
    assert kept is not None and kept.tests == () and kept.note == "prior was not tested"

    # an autosave from before evidence was kept: no record, no members -> the fill, without evidence
    doc_path = next(tmp_path.glob("review-*.json"))
    doc = json.loads(doc_path.read_text())
    for rec in doc["gaps"].values():
        rec.pop("evidence", None)
    doc["version"] = 2
    doc_path.write_text(json.dumps(doc))
    for p in tmp_path.glob("cand-*.npz"):
        with np.load(p) as z:
            arrays = {k: z[k] for k in z.files if not k.startswith("ev_")}
        np.savez_compressed(p, **arrays)
    old = _session()
    assert ReviewStore(tmp_path, s.sha256).load_into(old) == 2
    assert all(old.entry(g).candidate.evidence is None for g in s.gaps)
    assert np.array_equal(old.entry(s.gaps[1]).candidate.values, np.ones((10, 3)))


@pytest.mark.usefixtures("isolated_data")
def test_evidence_that_does_not_fit_the_take_is_dropped_and_the_fill_kept(tmp_path):
    s = _session()
    s.autosave = ReviewStore(tmp_path, s.sha256).save
    History(s).push(SetCandidates(s, [_with_evidence(s.gaps[0])]))
    (p,) = tmp_path.glob("cand-*.npz")
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["ev_bounds"] = np.array([[190, 220], [5, 25]], np.int64)  # past the take's 200 frames
    np.savez_compressed(p, **arrays)
    back = _session()
    assert ReviewStore(tmp_path, s.sha256).load_into(back) == 1
    c = back.entry(s.gaps[0]).candidate
    assert c is not None and c.evidence is None and c.quality == 1.0
    # a stretch longer than the gap does not fit a candidate file at all: the file is refused whole
    arrays["ev_values"] = np.zeros((8 * 30 + 1, 3), np.float32)
    np.savez_compressed(p, **arrays)
    with zipfile.ZipFile(p) as z:
        assert "ev_values.npy" in z.namelist()
    worse = _session()
    ReviewStore(tmp_path, s.sha256).load_into(worse)
    assert worse.entry(s.gaps[0]).candidate is None


@pytest.mark.slow
def test_an_averaged_fill_shows_the_blend_of_its_members_test_fills(wrist):
    (fill,) = fill_gaps(wrist.ctx, wrist.gaps, FillOptions(method="auto"))
    assert fill.method == "auto:average"
    ev = fill.evidence
    assert ev is not None and ev.method.startswith("average of ") and ev.tests
    for t in ev.tests:
        assert round(t.error, 2) == fill.auto.of("average").tests[_round(t)]
        truth = wrist.ctx.positions[t.start : t.stop, fill.gap.marker]
        assert t.error == pytest.approx(float(np.sqrt(((t.values - truth) ** 2).sum() / len(truth))), rel=1e-5)


def test_in_a_body_part_each_gap_shows_its_own_markers_tests_and_they_make_its_figure(take_ctx):
    cut = cut_markers(take_ctx, ("LWRA", "LWRB", "LFIN"), 1.0, np.random.default_rng(2))  # the hand, together
    options = FillOptions(method="auto", auto=AutoTuning(candidates=CLASSIC))
    fills = fill_gaps(cut.ctx, cut.gaps, options)
    assert len(fills) == 3 and all(isinstance(f, GapFill) for f in fills)
    chosen = fills[0].ref.chosen
    own = {o.gap: o for o in fill_gaps(cut.ctx, cut.gaps, FillOptions(method=chosen, classic=AUTO_CLASSIC))}
    for f in fills:
        ev = f.evidence
        assert ev is not None and ev.method == chosen and ev.tests
        for t in ev.tests:
            truth = cut.ctx.positions[t.start : t.stop, f.gap.marker]
            assert np.isfinite(truth).all()
            assert t.error == pytest.approx(float(np.sqrt(((t.values - truth) ** 2).sum() / len(truth))), rel=1e-5)
        # the marker's figure in the table: the mean of its own test errors and its own estimate
        assert f.quality == pytest.approx(np.mean([t.error for t in ev.tests] + [own[f.gap].quality]), rel=1e-9)
