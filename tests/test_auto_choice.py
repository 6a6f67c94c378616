"""Method auto: a local hide-and-recover test picks the method per gap group."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, Cancelled, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_at, labelled_only, score
from mocapfill_gui.engine.grouping import group_gaps, place_tests

CLASSIC = AutoTuning(candidates=("rigid", "pattern", "spline", "linear"))


@pytest.fixture(scope="module")
def ctx85():
    from conftest import TAKES, data_file

    return labelled_only(FillContext.from_take(load_take(data_file(TAKES, "85_12.c3d"))))


def test_grouping_links_gaps_that_vanish_together_only():
    body = [Gap(1, 100, 220), Gap(2, 102, 218), Gap(3, 110, 230)]
    chain = [Gap(4, 300, 310), Gap(5, 308, 330), Gap(6, 328, 350)]  # merely touching
    flicker = [Gap(7, 500, 1500), Gap(8, 900, 920)]  # a blip inside a long absence
    groups = group_gaps(body + chain + flicker)
    assert sorted(len(g.gaps) for g in groups) == [1, 1, 1, 1, 1, 3]
    assert {g.marker for g in groups[0].gaps} == {1, 2, 3} and (groups[0].start, groups[0].stop) == (100, 230)


def test_tests_are_placed_on_visible_data_and_never_overlap_per_marker():
    visible = np.ones((1000, 4), bool)
    visible[400:500, 0] = False
    groups = group_gaps([Gap(0, 400, 500), Gap(1, 420, 490)])
    assert len(groups) == 1
    for side in (-1, 1):
        placed = place_tests(groups, visible, side)
        hidden = np.zeros_like(visible)
        for tests in placed.values():
            for t in tests:
                assert visible[t.start - 1 : t.stop + 1, t.marker].all()
                assert not hidden[t.start : t.stop, t.marker].any()
                hidden[t.start : t.stop, t.marker] = True
                assert (t.stop <= 400) if side < 0 else (t.start >= 490)


def test_auto_picks_rigid_for_a_head_marker_and_records_why(ctx85):
    head = ctx85.labels.index("LFHD")
    cut = cut_at(ctx85, [head], 2000, 2240)
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=CLASSIC))
    assert isinstance(out, GapFill) and out.method == "auto:rigid"
    assert out.ref.chosen == "rigid" and {s.method for s in out.auto.scores} == set(CLASSIC.candidates)
    assert "hidden nearby frames" in out.quality_basis
    err = score(cut, [out]).rmse
    print(f"auto on LFHD 2 s: {err:.1f} mm (estimate {out.quality:.1f})")
    assert err < 20 and out.quality < 40


@pytest.mark.slow
def test_auto_is_close_to_the_best_single_method_on_scattered_gaps(ctx85):
    from mocapfill_gui.engine.evaluation import cut_scattered

    small = replace(ctx85, positions=ctx85.positions[:1200])
    cut = cut_scattered(small, 0.05, 0.2, np.random.default_rng(3))
    # the methods as auto runs them: its rigid candidate is the one best donor set (auto/choice.py)
    one_set = replace(FillOptions().classic, rigid_sets=1)
    errs = {
        m: score(cut, fill_gaps(cut.ctx, cut.gaps, FillOptions(method=m, classic=one_set))).rmse
        for m in CLASSIC.candidates
    }
    auto = score(cut, fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=CLASSIC)))
    print({k: round(v, 1) for k, v in errs.items()}, "auto", round(auto.rmse, 1))
    assert auto.filled == auto.removed
    assert auto.rmse <= 1.25 * min(errs.values())


def test_auto_cancels(ctx85):
    cut = cut_at(ctx85, [ctx85.labels.index("LWRA")], 500, 620)
    with pytest.raises(Cancelled):
        fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=CLASSIC), cancel=lambda: True)


def test_auto_falls_back_when_methods_refuse(ctx85):
    """A gap at the very start: linear and spline refuse, auto still fills it with another method."""
    wrist = ctx85.labels.index("LWRA")
    cut = cut_at(ctx85, [wrist], 0, 60)
    (out,) = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto", auto=CLASSIC))
    assert isinstance(out, GapFill) and out.ref.chosen in ("rigid", "pattern")
    assert out.auto.of("linear").score is None and out.auto.of("spline").score is None


@pytest.mark.slow
def test_auto_hands_over_results_as_it_goes_and_reports_honest_progress(ctx85):
    """Classic choices first, the prior's where it wins later; every gap settled by the end,
    and the final answer is what was last handed over."""
    arms = [ctx85.labels.index(m) for m in ("LELB", "LWRA", "LWRB", "LFRM", "LFIN")]
    cut = cut_at(ctx85, arms, 1500, 1620)
    single = cut_at(cut.ctx, [ctx85.labels.index("RKNE")], 3000, 3060)
    gaps = cut.gaps + single.gaps
    handed: list[tuple[list, list]] = []
    progress: list[tuple[float, str]] = []
    out = fill_gaps(
        single.ctx,
        gaps,
        FillOptions(method="auto"),
        progress=lambda f, m: progress.append((f, m)),
        partial=lambda o, s: handed.append((list(o), list(s))),
    )
    assert handed and all(isinstance(o, GapFill) for o, _ in [(o, s) for outs, s in handed for o in outs])
    first = handed[0][0]
    assert first and all(o.auto.of("prior").score is None for o in first)  # the classic choice came first
    settled = {g for _, s in handed for g in s}
    assert settled == set(gaps)
    last = {}
    for outs, _ in handed:
        for o in outs:
            last[o.gap] = o
    assert all(last[o.gap] is o for o in out)  # nothing new at the end: the front end saw it all
    fractions = [f for f, _ in progress]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert any(m.startswith("testing rigid") for _, m in progress) and any("prior" in m for _, m in progress)
    quality = {o.gap: o.quality for o in out}
    group = out[0].auto.group_quality
    assert group is not None and min(quality[g] for g in cut.gaps) <= group <= max(quality[g] for g in cut.gaps)


def test_auto_cancels_in_the_middle_of_the_prior(ctx85):
    calls = {"n": 0}

    def cancel():
        calls["n"] += 1
        return calls["n"] > 60  # well past the classic stage

    cut = cut_at(ctx85, [ctx85.labels.index(m) for m in ("LELB", "LWRA", "LFIN")], 1500, 1740)
    with pytest.raises(Cancelled):
        fill_gaps(cut.ctx, cut.gaps, FillOptions(method="auto"), cancel=cancel)


@pytest.mark.slow
def test_a_fill_kept_after_the_prior_was_tested_and_lost_shows_the_prior_s_tests(ctx85):
    """The classic choice is handed over first; the prior's tests come later and lose here
    (85_12, the left arm hidden 1 s: 268-372 mm against linear's 232). The fill stays, and the
    evidence the technician judges it by must say what the prior scored, not that it was never tried."""
    from conftest import TAKES, data_file

    arm = [ctx85.labels.index(m) for m in ("LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN")]
    cut = cut_at(ctx85, arm, 3242, 3362)
    prior = [str(data_file(TAKES, n)) for n in ("01_01.c3d", "HDM_mm_01-02_03_120.c3d")]
    handed: list[list] = []
    out = fill_gaps(
        cut.ctx, cut.gaps, FillOptions(method="auto", prior=prior), partial=lambda o, s: handed.append(list(o))
    )
    assert all(isinstance(o, GapFill) for o in out)
    first = {o.gap: o for o in handed[0]}
    kept = [o for o in out if o.method == first[o.gap].method]
    assert kept, "the prior won here; the case no longer shows a kept classic fill"
    for o in kept:
        prior_score = o.auto.of("prior")
        assert prior_score is not None and any(t is not None for t in prior_score.tests), o.auto
        assert "prior" in o.quality_basis
