"""The prior's quality estimate measured on the gaps' pattern hidden nearby (prior/holdout.py):
it follows the settings (a setting that makes the local tests worse never lowers it), it never
finds its own truth among the neighbours, and auto's test runs do not pay for it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill, PriorTuning
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only
from mocapfill_gui.engine.fill_meta import Family, MethodRef, PriorParams, Search
from mocapfill_gui.engine.prior import holdout, quality
from mocapfill_gui.engine.prior.fill import run_prior


@pytest.fixture(scope="module")
def take():
    from tests.conftest import TAKES, data_file

    return labelled_only(FillContext.from_take(load_take(data_file(TAKES, "01_01.c3d"))))


@pytest.fixture(scope="module")
def scattered(take):
    """Short scattered occlusions in the take's first 1500 frames (the estimate's weak point before)."""
    part = replace(take, positions=take.positions[:1500].copy())
    return cut_scattered(part, 0.03, 0.2, np.random.default_rng(7))


def _fills(cut, **fields) -> dict[Gap, GapFill]:
    out = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", prior=None, **fields))
    return {o.gap: o for o in out if isinstance(o, GapFill)}


def test_estimate_is_monotone_in_the_holdout_error():
    errs = np.geomspace(0.1, 500.0, 60)
    for frames in (1, 5, 30, 120, 480):
        for test_frames in (1, 5, 30, 120, 480):
            qs = [quality.combined(e, frames, test_frames) for e in errs]
            assert np.all(np.diff(qs) >= 0), (frames, test_frames)
            assert qs[-1] > qs[0]


def test_a_lone_gap_follows_its_test_and_a_one_sided_gap_keeps_the_spread():
    g = Gap(0, 100, 340)
    params = PriorParams(32, 1.0, 30.0, 1000.0, 10.0, True, "db", 1000, Search.UNIT, 40.0, True)
    fill = GapFill(g, np.zeros((240, 3)), MethodRef.of("prior", Family.PRIOR), params, quality=40.0)
    lone = quality.with_holdout(fill, holdout.Holdout(10.0, 480, 2))
    assert lone.quality == pytest.approx(quality.LONE_SCALE * 10.0) and lone.params.holdout.error == 10.0
    short = quality.with_holdout(fill, holdout.Holdout(10.0, 120, 2))  # tests of 60 frames for a 240-frame gap
    assert short.quality == pytest.approx(quality.LONE_SCALE * 10.0 * 4.0)
    assert quality.with_holdout(fill, None) is fill
    one_sided = replace(fill, params=replace(params, two_borders=False))
    assert quality.with_holdout(one_sided, holdout.Holdout(10.0, 480, 2)).quality == 40.0


@pytest.mark.slow
def test_a_setting_that_makes_the_local_tests_worse_never_lowers_the_estimate(scattered):
    # low smoothness and k = 4 make the prior's fills (and so its hidden-nearby tests) rougher
    good, bad = _fills(scattered), _fills(scattered, k=4, w_smooth=10.0)
    both = [g for g in good if g in bad and good[g].params.holdout and bad[g].params.holdout]
    assert len(both) > 20
    worse = [g for g in both if bad[g].params.holdout.error > good[g].params.holdout.error]
    assert len(worse) > 5  # the setting did make some tests worse
    for g in worse:
        assert bad[g].quality >= good[g].quality, g
    # and the estimate follows the true error over the gaps (median ratio within 0.5-2)
    for fills in (good, bad):
        ratio = [
            np.linalg.norm(o.values - scattered.truth[g.start : g.stop, g.marker], axis=1).mean() / o.quality
            for g, o in fills.items()
        ]
        assert 0.5 <= float(np.median(ratio)) <= 2.0


def test_the_test_stretches_are_hidden_from_the_takes_own_frames(take):
    # the take's own frames are the only prior: if a test stretch were still among them, its
    # nearest neighbour would be itself and the measured error about zero
    part = replace(take, positions=take.positions[:900].copy())
    m = part.labels.index("LWRA")
    gap = Gap(m, 450, 480)
    part.positions[gap.start : gap.stop, m] = np.nan
    got = holdout.measure(part, [gap], FillOptions(method="prior", prior=None), run_prior, lambda f, s: None, bool)
    assert got[gap].tests == 2 and got[gap].frames == 2 * gap.frames
    assert got[gap].error > 1.0  # mm: a real error, not a fill that found its own truth


def test_values_only_runs_skip_the_holdout(take):
    part = replace(take, positions=take.positions[:900].copy())
    m = part.labels.index("LWRA")
    gap = Gap(m, 450, 480)
    part.positions[gap.start : gap.stop, m] = np.nan
    opts = FillOptions(method="prior", prior=None)
    (quick,) = fill_gaps(part, [gap], replace(opts, values_only=True))
    (off,) = fill_gaps(part, [gap], replace(opts, prior_tuning=PriorTuning(holdout=False)))
    (full,) = fill_gaps(part, [gap], opts)
    assert isinstance(quick, GapFill) and isinstance(off, GapFill) and isinstance(full, GapFill)
    assert quick.params.holdout is None and off.params.holdout is None
    assert full.params.holdout is not None and "hidden nearby" in full.quality_basis
    # the tests behind the estimate go with the fill, for the review's overlay of local tests
    assert full.evidence is not None and len(full.evidence.tests) == 2 and quick.evidence is None
    for t in full.evidence.tests:
        truth = part.positions[t.start : t.stop, m]
        assert t.values.shape == (t.stop - t.start, 3) and np.isfinite(truth).all()
        assert t.error == pytest.approx(np.sqrt(((t.values - truth) ** 2).sum(axis=1).mean()), rel=1e-3)
    rms = np.sqrt(np.mean([t.error**2 for t in full.evidence.tests]))
    assert full.params.holdout.error == pytest.approx(rms, rel=1e-6)
    np.testing.assert_array_equal(full.values, off.values)  # the test changes the estimate, never the fill


@pytest.mark.slow
def test_partial_results_come_once_with_their_final_estimate(take):
    part = replace(take, positions=take.positions[:900].copy())
    gaps = [Gap(part.labels.index(lab), 300 + 200 * i, 330 + 200 * i) for i, lab in enumerate(("LWRA", "RKNE"))]
    for g in gaps:
        part.positions[g.start : g.stop, g.marker] = np.nan
    calls: list[tuple[list, list]] = []
    out = run_prior(
        part, gaps, FillOptions(method="prior", prior=None), lambda f, s: None, bool, lambda o, s: calls.append((o, s))
    )
    # one hand-over, with the measured estimate: a candidate whose estimate changed later would
    # be two undo steps in the review ("Fill", then "Refine" of the same values)
    assert len(calls) == 1 and sorted(calls[0][1]) == sorted(gaps)
    handed = {o.gap: o for o in calls[0][0]}
    for o in out:
        assert isinstance(o, GapFill) and handed[o.gap] is o and o.params.holdout is not None


def test_one_gap_of_a_hidden_body_part_asked_alone_is_still_a_body_part(take):
    """Refilling one gap of a vanished arm alone (the review's modifier fill) must not test it
    with the rest of the arm in view: the take's co-vanishing gaps decide, not the gaps asked."""
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at

    arm = cut_at(take, [take.labels.index(m) for m in BODY_PARTS["left arm"]], 1200, 1440)
    one = [g for g in arm.gaps if g.marker == take.labels.index("LWRA")]
    assert len(one) == 1 and len(arm.gaps) >= 3
    assert holdout.lone_gaps(arm.ctx, one) == set()  # part of a body part: the spread's estimate
    assert holdout.lone_gaps(arm.ctx, arm.gaps) == set()
    lone = cut_at(take, [take.labels.index("LWRA")], 1200, 1320)
    assert holdout.lone_gaps(lone.ctx, lone.gaps) == set(lone.gaps)
