"""The soft skeleton: distances learned from the take's visible frames, and the solve that keeps them."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_at, labelled_only, score
from mocapfill_gui.engine.prior import distances
from mocapfill_gui.engine.prior.synthesis import Pairs, Run, solve_unit


@pytest.fixture(scope="module")
def hdm():
    from tests.conftest import TAKES, data_file

    return FillContext.from_take(load_take(data_file(TAKES, "HDM_mm_01-02_03_120.c3d")))


def test_partners_are_the_markers_of_the_same_and_next_segment(hdm):
    labels = hdm.labels
    model = distances.learn(hdm.positions, [labels.index("LWRA"), labels.index("LFHD")])
    wrist = {labels[j]: (mean, sd) for j, mean, sd in model.pairs_for(labels.index("LWRA"))}
    assert "LWRB" in wrist and "LELB" in wrist  # the other wrist marker, and across the joint the elbow
    assert wrist["LWRB"][1] < 3.0 and 200 < wrist["LELB"][0] < 300  # rigid; a forearm's length
    head = {labels[j] for j, _, _ in model.pairs_for(labels.index("LFHD"))}
    assert {"RFHD", "LBHD", "RBHD"} <= head
    assert not {"LTOE", "RTOE", "LANK"} & head


def _run(target: np.ndarray) -> Run:
    n = len(target)
    return Run(target, np.full((n + 1, 3), np.nan), np.zeros((0, 3)), np.zeros((0, 3)), np.ones(n))


def test_gauss_newton_pulls_a_marker_onto_its_distances():
    # three fixed partners at known distances fix a point; the pose target is 40 mm off it
    anchors = np.array([[0.0, 0, 0], [100, 0, 0], [0, 100, 0]])
    truth = np.array([30.0, 40, 50])
    n = 20
    target = np.repeat((truth + [40.0, -20, 10])[None], n, axis=0)
    a = np.repeat(np.arange(n), 3)
    fixed = np.tile(anchors, (n, 1))
    d = np.linalg.norm(fixed - truth, axis=1)
    pairs = Pairs(a, np.full(a.size, -1), fixed, d, d, np.full(a.size, 50.0))
    plain = solve_unit([_run(target)], 0.0, 10.0)[0]
    held = solve_unit([_run(target)], 0.0, 10.0, pairs)[0]
    assert np.linalg.norm(plain - truth, axis=1).max() > 35
    assert np.linalg.norm(held - truth, axis=1).max() < 5
    assert np.abs(np.linalg.norm(held[:, None] - anchors, axis=2) - d[:3]).max() < 3


def test_cancel_is_heard_between_gauss_newton_steps():
    # a unit of hundreds of gaps takes a tenth of a second a step: Cancel must not wait for all
    anchors = np.array([[0.0, 0, 0], [100, 0, 0], [0, 100, 0]])
    n = 20
    target = np.repeat(np.array([[70.0, 20, 60]]), n, axis=0)
    a = np.repeat(np.arange(n), 3)
    fixed = np.tile(anchors, (n, 1))
    d = np.full(a.size, 50.0)
    pairs = Pairs(a, np.full(a.size, -1), fixed, d, d, np.full(a.size, 50.0))
    asked = []

    def cancel():
        asked.append(1)
        return len(asked) >= 2  # the second step

    with pytest.raises(Cancelled):
        solve_unit([_run(target)], 0.0, 10.0, pairs, cancel)
    assert len(asked) == 2
    assert solve_unit([_run(target)], 0.0, 10.0, pairs, lambda: False)[0].shape == (n, 3)


def test_two_filled_markers_keep_their_distance_to_each_other():
    n = 30
    t = np.linspace(0, 1, n)[:, None]
    a_target = np.hstack([100 * t, np.zeros((n, 2))])
    b_target = a_target + [60.0, 0, 0]  # the neighbours say 60 mm apart, the take says 100
    a_idx = np.arange(n)
    pairs = Pairs(a_idx, a_idx + n, np.zeros((n, 3)), np.full(n, 100.0), np.full(n, 100.0), np.full(n, 50.0))
    xa, xb = solve_unit([_run(a_target), _run(b_target)], 0.0, 1.0, pairs)
    assert np.abs(np.linalg.norm(xb - xa, axis=1) - 100).max() < 5


def test_the_skeleton_term_brings_a_single_marker_closer_to_the_truth(hdm):
    col = hdm.labels.index("LWRA")
    pos = hdm.positions.copy()
    truth = pos[1500:1740, col].copy()
    pos[1500:1740, col] = np.nan
    ctx = FillContext(pos, hdm.labels, hdm.rate, "cut")
    gap = [Gap(col, 1500, 1740)]

    def rms(o: FillOptions) -> float:
        (r,) = fill_gaps(ctx, gap, o)
        assert isinstance(r, GapFill)
        return float(np.sqrt(np.mean(np.sum((r.values - truth) ** 2, axis=1))))

    loose, held = rms(FillOptions(method="prior", w_skeleton=0.0)), rms(FillOptions(method="prior"))
    assert held < 0.7 * loose and held < 60.0


def test_a_filled_hand_stays_at_its_forearms_length_from_the_elbow():
    from tests.conftest import TAKES, data_file

    ctx = labelled_only(FillContext.from_take(load_take(data_file(TAKES, "85_12.c3d"))))
    hand = [ctx.labels.index(m) for m in ("LWRA", "LWRB", "LFIN")]
    elbow = ctx.labels.index("LELB")
    seen = np.isfinite(ctx.positions[:, [*hand, elbow]]).all(axis=(1, 2))
    start = int(np.flatnonzero(seen[1000:] & np.all([np.roll(seen, -i)[1000:] for i in range(400)], axis=0))[0]) + 1000
    cut = cut_at(ctx, hand, start, start + 360)  # 3 s
    forearm = np.linalg.norm(cut.truth[:, hand[0]] - cut.truth[:, elbow], axis=1)
    length = float(np.nanmedian(forearm))

    def fill(w: float) -> tuple[float, float]:
        out = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", w_skeleton=w))
        assert all(isinstance(o, GapFill) for o in out)
        wrist = next(o for o in out if o.gap.marker == hand[0]).values
        drift = np.abs(np.linalg.norm(wrist - ctx.positions[start : start + 360, elbow], axis=1) - length)
        return float(np.percentile(drift, 95)), score(cut, out).rmse

    loose, held = fill(0.0), fill(FillOptions().w_skeleton)
    print(
        f"forearm length {length:.0f} mm; 95th pct drift from it {loose[0]:.1f} -> {held[0]:.1f} mm, "
        f"RMSE {loose[1]:.1f} -> {held[1]:.1f} mm"
    )
    assert held[0] < 0.5 * loose[0] and held[0] < 15.0
    assert held[1] <= loose[1]
