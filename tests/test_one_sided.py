"""One-sided gaps (at the take's start or end): auto extrapolates only with prior or rigid."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, FillContext, FillOptions, GapFill, Unfillable
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_at, labelled_only, score

FLAT = AutoTuning(candidates=("pattern", "spline", "linear"))


@pytest.fixture(scope="module")
def ctx85():
    from conftest import TAKES, data_file

    return labelled_only(FillContext.from_take(load_take(data_file(TAKES, "85_12.c3d"))))


def test_auto_fills_the_takes_start_only_with_a_method_that_extrapolates(ctx85):
    wrist = ctx85.labels.index("LWRA")
    cut = cut_at(ctx85, [wrist], 0, 120)
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=AutoTuning(candidates=("rigid", "pattern"))))
    assert isinstance(out, GapFill) and out.method == "auto:rigid"
    assert out.auto.of("pattern").score is None  # out of the running, though its tests were fine
    print(f"auto at the take's start: {score(cut, [out]).rmse:.1f} mm")


def test_auto_leaves_a_gap_at_the_takes_end_unfilled_rather_than_continue_it_flat(ctx85):
    head = ctx85.labels.index("LFHD")
    n = ctx85.n_frames
    cut = cut_at(ctx85, [head], n - 100, n)
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=FLAT))
    assert isinstance(out, Unfillable)
    assert "take's end" in out.reason and "prior, rigid" in out.reason


def test_an_explicit_pattern_fill_still_extrapolates_when_asked(ctx85):
    head = ctx85.labels.index("LFHD")
    cut = cut_at(ctx85, [head], 0, 100)
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="pattern"))
    assert isinstance(out, GapFill) and out.method == "pattern" and out.params.one_sided


def test_where_no_method_fills_a_whole_body_part_each_member_is_decided_alone(ctx85):
    """The head vanishes at the take's start: two markers from frame 0 (no method here may
    extrapolate), two a little later. The whole group has no method; its two-sided members are
    filled all the same, and the others say what every method answered."""
    pos = ctx85.positions.copy()
    front = [ctx85.labels.index(m) for m in ("LFHD", "RFHD")]
    back = [ctx85.labels.index(m) for m in ("LBHD", "RBHD")]
    pos[0:100, front] = np.nan
    pos[4:96, back] = np.nan
    ctx = replace(ctx85, positions=pos)
    gaps = [Gap(m, 0, 100) for m in front] + [Gap(m, 4, 96) for m in back]
    handed: list = []
    out = fill_gaps(ctx, gaps, FillOptions(method="auto", auto=FLAT), partial=lambda o, s: handed.extend(o))
    by = {o.gap.marker: o for o in out}
    for m in back:
        o = by[m]
        assert isinstance(o, GapFill) and o.ref.by_auto and o.ref.chosen in FLAT.candidates
        assert "decided on its own" in o.quality_basis and o.quality is not None and o.auto is not None
    for m in front:
        o = by[m]
        assert isinstance(o, Unfillable) and "()" not in o.reason
        assert all(f"{c}: " in o.reason for c in FLAT.candidates) and "take's start" in o.reason
    last = {o.gap: o for o in handed}
    assert all(last[o.gap] is o or not isinstance(o, GapFill) for o in out)  # what was shown is the answer


def test_a_cut_asked_past_the_takes_end_stops_at_it_and_the_prior_fills_it(ctx85):
    wrist = ctx85.labels.index("LWRA")
    n = ctx85.n_frames
    cut = cut_at(ctx85, [wrist], n - 60, n + 40)
    assert cut.gaps == [Gap(wrist, n - 60, n)]
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", self_prior=True))
    assert isinstance(out, GapFill) and out.values.shape == (60, 3) and np.isfinite(out.values).all()
    with pytest.raises(ValueError, match="not inside the take"):
        cut_at(ctx85, [wrist], n, n + 10)
