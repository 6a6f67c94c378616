"""Model averaging in auto: candidates blended by how well they did in auto's local tests."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.auto import average
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_at, cut_markers, labelled_only, score


def test_clearly_worse_candidates_get_no_weight():
    w = average.weights(np.array([10.0, 12.0, 25.0, 40.0, np.inf]))
    assert average.WITHIN < 4 and w[3] == 0 and w[4] == 0 and abs(w.sum() - 1) < 1e-12
    assert w[0] > w[1] > w[2] > 0 and np.isclose(w[0] / w[1], (12 / 10) ** 2)
    assert np.isclose(w[0] / w[2], (25 / 10) ** 2)  # inverse variance: 2.5x as wrong, 1/6 of the weight
    assert average.weights(np.array([np.inf, np.inf])).sum() == 0


def test_the_blend_is_scored_on_the_same_tests_and_its_errors_can_cancel():
    truth = np.zeros((100, 1, 3))
    t = Gap(0, 10, 20)
    high, low = np.full((10, 3), 1.0), np.full((10, 3), -1.0)  # each 1.73 off, in opposite directions
    values = {(0, 0): {t: high}, (1, 0): {t: low}}
    mix = average.blend(np.array([1.0, 1.0]), np.array([np.nan, np.nan]), values, [[t]], truth)
    assert mix is not None and mix.errors[0] < 1e-12 and mix.score < 1e-12
    assert average.blend(np.array([1.0, 5.0]), np.array([1.0, 5.0]), values, [[t]], truth) is None  # one member


def test_a_weak_third_member_does_not_spoil_the_blend_of_the_best_two():
    truth = np.zeros((100, 1, 3))
    t = Gap(0, 10, 20)
    high, low, far = np.full((10, 3), 1.0), np.full((10, 3), -1.0), np.full((10, 3), 2.5)
    values = {(0, 0): {t: high}, (1, 0): {t: low}, (2, 0): {t: far}}
    score = np.array([1.0, 1.0, 2.5])
    mix = average.blend(score, np.full(3, np.nan), values, [[t]], truth)
    assert mix is not None and mix.weights[2] == 0 and mix.score < 1e-12  # the best two cancel
    spoiled = average.weights(score, np.inf)  # all three: the third pulls the blend off
    assert spoiled[2] > 0


@pytest.mark.slow
def test_auto_blends_prior_and_rigid_on_a_wrist_and_records_the_weights():
    from conftest import TAKES, data_file

    ctx = labelled_only(FillContext.from_take(load_take(data_file(TAKES, "01_01.c3d"))))
    cut = cut_markers(ctx, ("LWRA",), 1.0, np.random.default_rng(1))
    (single,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=AutoTuning(average=False)))
    (mixed,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto"))
    assert isinstance(mixed, GapFill) and mixed.method == "auto:average"
    weights = mixed.ref.weights()
    assert set(weights) == {"prior", "rigid"} and abs(sum(weights.values()) - 1) < 0.01
    assert mixed.auto.of("average").score < min(mixed.auto.of(m).score for m in weights)
    err_single, err_mixed = score(cut, [single]).rmse, score(cut, [mixed]).rmse
    members = {m: score(cut, fill_gaps(cut.ctx, cut.gaps, FillOptions(method=m))).rmse for m in weights}
    print(f"LWRA 1 s: {single.method} {err_single:.1f} mm, blend {err_mixed:.1f} mm, members {members}")
    # the blend beats its worse member clearly and the single choice (auto alone: prior, 13.8 mm;
    # blend 8.7; auto weighs the classic methods' uncalibrated estimates, scores._comparable)
    assert err_mixed < 0.8 * max(members.values())
    assert err_mixed < err_single


@pytest.mark.slow
def test_a_prior_that_cannot_win_alone_is_still_tested_and_joins_the_blend():
    """C7 on the acrobatics take (85_12) hidden 1 s, prior from the other actors: the prior's own
    estimate (22.5 mm) left it no chance against rigid's 12.3 alone, so it used to go untested and
    rigid filled the gap alone (14.7 mm); within the blend window it is tested and takes a fifth."""
    from conftest import TAKES, data_file

    ctx = labelled_only(FillContext.from_take(load_take(data_file(TAKES, "85_12.c3d"))))
    cut = cut_at(ctx, [ctx.labels.index("C7")], 1748, 1868)
    prior = [str(data_file(TAKES, n)) for n in ("01_01.c3d", "HDM_mm_01-02_03_120.c3d")]
    (alone,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", prior=prior, auto=AutoTuning(average=False)))
    (mixed,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", prior=prior))
    assert isinstance(alone, GapFill) and alone.method == "auto:rigid"
    assert isinstance(mixed, GapFill) and mixed.method == "auto:average"
    assert all(e is not None for e in mixed.auto.of("prior").tests)  # tested
    weights = mixed.ref.weights()
    assert set(weights) == {"prior", "rigid"} and 0.1 < weights["prior"] < weights["rigid"]
    err_alone, err_mixed = score(cut, [alone]).rmse, score(cut, [mixed]).rmse
    print(f"C7 1 s on 85_12: rigid {err_alone:.1f} mm, blend {err_mixed:.1f} mm")
    assert err_mixed < 0.8 * err_alone
