"""Model averaging in auto: candidates blended by how well they did in auto's local tests."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine import auto_average
from mocapfill_gui.engine.api import AutoTuning, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_markers, labelled_only, score


def test_clearly_worse_candidates_get_no_weight():
    w = auto_average.weights(np.array([10.0, 12.0, 30.0, np.inf]))
    assert w[2] == 0 and w[3] == 0 and abs(w.sum() - 1) < 1e-12
    assert w[0] > w[1] > 0 and np.isclose(w[0] / w[1], (12 / 10) ** 2)
    assert auto_average.weights(np.array([np.inf, np.inf])).sum() == 0


def test_the_blend_is_scored_on_the_same_tests_and_its_errors_can_cancel():
    truth = np.zeros((100, 1, 3))
    t = Gap(0, 10, 20)
    high, low = np.full((10, 3), 1.0), np.full((10, 3), -1.0)  # each 1.73 off, in opposite directions
    values = {(0, 0): {t: high}, (1, 0): {t: low}}
    mix = auto_average.blend(np.array([1.0, 1.0]), np.array([np.nan, np.nan]), values, [[t]], truth)
    assert mix is not None and mix.errors[0] < 1e-12 and mix.score < 1e-12
    assert auto_average.blend(np.array([1.0, 5.0]), np.array([1.0, 5.0]), values, [[t]], truth) is None  # one member


@pytest.mark.slow
def test_auto_blends_prior_and_rigid_on_a_wrist_and_records_the_weights():
    from conftest import TAKES, data_file

    ctx = labelled_only(FillContext.from_take(load_take(data_file(TAKES, "01_01.c3d"))))
    cut = cut_markers(ctx, ("LWRA",), 1.0, np.random.default_rng(1))
    (single,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=AutoTuning(average=False)))
    (mixed,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto"))
    assert isinstance(mixed, GapFill) and mixed.method == "auto:average"
    weights = mixed.params["weights"]
    assert set(weights) == {"prior", "rigid"} and abs(sum(weights.values()) - 1) < 0.01
    assert mixed.params["scores"]["average"] < min(mixed.params["scores"][m] for m in weights)
    err_single, err_mixed = score(cut, [single]).rmse, score(cut, [mixed]).rmse
    print(f"LWRA 1 s: {single.method} {err_single:.1f} mm, blend {err_mixed:.1f} mm")
    assert err_mixed < err_single
