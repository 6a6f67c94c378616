"""Classic fills on real takes: known gaps cut into complete takes, refusals, runners, vendor files.

Accuracy bounds were set from the RMSE table this file prints (``pytest -s``), with margin.
HDM's unlabeled points ``*0 *1 *2`` are exact copies of real markers (LFHD, STRN, ...), which
would make pattern and rigid fills trivially perfect, so they are dropped before cutting.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from conftest import TAKES, VENDORS, data_file
from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import Cancelled, ClassicTuning, FillContext, FillError, FillOptions, GapFill, Unfillable
from mocapfill_gui.engine.classic import fills as cf
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.fill_meta import DonorChoice
from mocapfill_gui.engine.registry import Family, names
from timings import record

COMPLETE = ["85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
MARKERS = ["LWRA", "RKNE", "LFHD", "STRN"]
DURATIONS = [0.25, 1.0, 4.0]
METHODS = names(Family.CLASSIC)[::-1]  # linear, spline, pattern, rigid
FILLS = {"linear": cf.fill_linear, "spline": cf.fill_spline, "pattern": cf.fill_pattern, "rigid": cf.fill_rigid}

_cache: dict[str, FillContext] = {}


def context(folder, name: str, drop_unlabeled: bool = True) -> FillContext:
    key = f"{folder.name}/{name}/{drop_unlabeled}"
    if key not in _cache:
        ctx = FillContext.from_take(load_take(data_file(folder, name)))
        keep = [i for i, s in enumerate(ctx.labels) if not (drop_unlabeled and s.startswith("*"))]
        _cache[key] = FillContext(ctx.positions[:, keep], [ctx.labels[i] for i in keep], ctx.rate, ctx.name)
    return _cache[key]


def cut(ctx: FillContext, label: str, start: int, stop: int) -> tuple[FillContext, Gap, np.ndarray]:
    """A copy of the take with ``label`` hidden on [start, stop); returns the removed truth too."""
    m = ctx.labels.index(label)
    pos = ctx.positions.copy()
    truth = pos[start:stop, m].copy()
    pos[start:stop, m] = np.nan
    return FillContext(pos, ctx.labels, ctx.rate, ctx.name), Gap(m, start, stop), truth


def rmse(values: np.ndarray, truth: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((values - truth) ** 2, axis=1))))


@pytest.fixture(scope="module")
def table():
    """Every method on every cut gap: rows of (take, marker, seconds, start, {method: (rmse, quality, fill)})."""
    rows = []
    for name in COMPLETE:
        full = context(TAKES, name)
        n = full.n_frames
        for label in MARKERS:
            for seconds in DURATIONS:
                length = int(round(seconds * full.rate))
                starts = [n // 2 - length // 2] if n < 2000 else [n // 3, 2 * n // 3]
                for start in starts:
                    ctx, gap, truth = cut(full, label, start, start + length)
                    res = {}
                    for method, fill in FILLS.items():
                        try:
                            out = fill(ctx, gap)
                            res[method] = (rmse(out.values, truth), out.quality, out)
                        except FillError as e:
                            res[method] = (np.nan, None, str(e))
                    rows.append((name.split(".")[0][:6], label, seconds, start, res, ctx))
    return rows


def median(table, method, seconds=None, marker=None) -> float:
    vals = [
        r[4][method][0] for r in table if (seconds is None or r[2] == seconds) and (marker is None or r[1] == marker)
    ]
    return float(np.nanmedian(vals))


@pytest.mark.slow
def test_rmse_table(table):
    print("\nRMSE vs removed truth, mm (estimated quality in brackets)")
    print(f"{'take':7s}{'marker':7s}{'s':>5s}" + "".join(f"{m:>18s}" for m in METHODS))
    for take, label, seconds, _, res, _ in table:
        cells = []
        for m in METHODS:
            e, q, _ = res[m]
            cells.append(f"{e:8.1f} [{q:6.1f}]" if q is not None else f"{e:8.1f} [  --  ]")
        print(f"{take:7s}{label:7s}{seconds:5.2f}" + "".join(f"{c:>18s}" for c in cells))
    for seconds in DURATIONS:
        print(f"median {seconds:4.2f} s: " + "  ".join(f"{m} {median(table, m, seconds):6.1f}" for m in METHODS))
    assert all(np.isfinite(r[4][m][0]) for r in table for m in METHODS), (
        "a cut gap in the middle of a complete take was refused"
    )


def test_rigid_is_nearly_exact_on_the_head(table):
    for take, label, seconds, _, res, _ in table:
        if label == "LFHD":
            assert res["rigid"][0] < (15.0 if seconds <= 1 else 20.0), (take, seconds, res["rigid"][0])
            assert set(res["rigid"][2].donors) <= {"RFHD", "LBHD", "RBHD"}


def test_linear_and_spline_accuracy_bounds(table):
    # measured medians (mm): linear 49 / 176 / 559, spline 14 / 170 / 498 for 0.25 / 1 / 4 s
    assert median(table, "linear", 0.25) < 80
    assert median(table, "linear", 1.0) < 300
    assert median(table, "spline", 0.25) < 30
    assert median(table, "spline", 0.25) < median(table, "linear", 0.25)


def test_donor_methods_beat_linear_on_long_gaps(table):
    # measured medians (mm) on 1 / 4 s gaps: pattern 47 / 114, rigid 9.9 / 16
    for seconds in (1.0, 4.0):
        assert median(table, "pattern", seconds) < 0.5 * median(table, "linear", seconds)
        assert median(table, "rigid", seconds) < 0.2 * median(table, "linear", seconds)
    assert median(table, "rigid", 4.0) < 40
    assert median(table, "pattern", 4.0) < 200


def test_quality_estimates_are_honest(table):
    """Each method's estimate is within a factor 3 of the true RMSE on most cut gaps."""
    for m in METHODS:
        ratios = np.array([r[4][m][1] / r[4][m][0] for r in table if r[4][m][1] is not None and r[4][m][0] > 0.5])
        assert ratios.size >= 0.8 * len(table), m
        within = np.mean((ratios > 1 / 3) & (ratios < 3))
        print(f"\n{m}: quality/true median {np.median(ratios):.2f}, within x3 in {within:.0%}")
        assert within >= 0.7, m
        assert all(r[4][m][2].quality_basis for r in table)


def test_fills_meet_the_visible_borders(table):
    """The first and last filled frames sit next to the visible samples, as the truth did."""
    worst = {}
    for take, label, seconds, _start, res, ctx in table:
        m = ctx.labels.index(label)
        pos, full = ctx.positions, context(TAKES, next(n for n in COMPLETE if n.startswith(take))).positions
        for method in METHODS:
            fill = res[method][2]
            a, b = fill.gap.start, fill.gap.stop
            for filled, visible, true_step in (
                (fill.values[0], pos[a - 1, m], np.linalg.norm(full[a, m] - full[a - 1, m])),
                (fill.values[-1], pos[b, m], np.linalg.norm(full[b - 1, m] - full[b, m])),
            ):
                jump = np.linalg.norm(filled - visible)
                worst[method] = max(worst.get(method, 0.0), jump - true_step)
                assert jump < 2 * true_step + 10.0, (take, label, seconds, method, jump, true_step)
    print("\nlargest border jump beyond the true frame step, mm:", {k: round(v, 1) for k, v in worst.items()})


def test_rigid_donors_stay_on_the_segment(table):
    for _take, label, _seconds, _, res, _ in table:
        if label == "LWRA":
            assert "LWRB" in res["rigid"][2].donors or "LFRM" in res["rigid"][2].donors
        if label == "RKNE":  # a knee has no three-marker segment; the shank cluster serves best
            assert {"RSHN", "RTHI", "RANK"} & set(res["rigid"][2].donors)


# ---------------------------------------------------------------- refusals


@pytest.mark.parametrize("method", ["linear", "spline"])
def test_gap_touching_start_or_end_is_refused_by_interpolation(method):
    full = context(TAKES, "85_02.c3d")
    n = full.n_frames
    for (a, b), word in (((0, 60), "start"), ((n - 60, n), "end")):
        ctx, gap, _ = cut(full, "LWRA", a, b)
        out = fill_gaps(ctx, [gap], FillOptions(method=method))[0]
        assert isinstance(out, Unfillable) and out.method == method
        assert f"gap touches the {word} of the take" in out.reason


def test_donor_fills_handle_a_gap_at_the_take_start():
    ctx, gap, truth = cut(context(TAKES, "85_12.c3d"), "LFHD", 0, 120)
    rigid = cf.fill_rigid(ctx, gap)
    assert rigid.params.sides == ("after",) and rmse(rigid.values, truth) < 15
    pattern = cf.fill_pattern(ctx, gap)
    assert pattern.params.one_sided and np.linalg.norm(pattern.values[-1] - ctx.positions[120, gap.marker]) < 25


def test_no_donor_visible_is_refused():
    ctx, gap, _ = cut(context(TAKES, "85_02.c3d"), "STRN", 300, 420)
    ctx.positions[330:340] = np.nan  # every marker lost for a moment inside the gap
    for method in ("pattern", "rigid"):
        out = fill_gaps(ctx, [gap], FillOptions(method=method))[0]
        assert isinstance(out, Unfillable)
        assert "visible through the whole gap" in out.reason
    assert cf.donor_candidates(ctx, gap, "pattern") == []


def test_user_donor_not_visible_throughout_is_refused():
    ctx, gap, _ = cut(context(TAKES, "85_02.c3d"), "LFHD", 300, 420)
    ctx.positions[350:360, ctx.labels.index("RFHD")] = np.nan
    for method, donors in (("pattern", ("RFHD",)), ("rigid", ("RFHD", "LBHD", "RBHD"))):
        out = fill_gaps(ctx, [gap], FillOptions(method=method, donors=donors))[0]
        assert isinstance(out, Unfillable)
        assert "RFHD is not visible throughout the gap" in out.reason and "frames 350..359" in out.reason
    auto = cf.fill_rigid(ctx, gap)
    assert "RFHD" not in auto.donors


def test_bad_user_donor_lists_are_refused():
    ctx, gap, _ = cut(context(TAKES, "85_02.c3d"), "LFHD", 300, 420)
    cases = [
        ("pattern", ("NOPE",), "no marker named 'NOPE'"),
        ("pattern", ("RFHD", "LBHD"), "exactly one donor"),
        ("pattern", ("LFHD",), "its own donor"),
        ("rigid", ("RFHD", "LBHD"), "at least 3 donors"),
    ]
    for method, donors, words in cases:
        out = fill_gaps(ctx, [gap], FillOptions(method=method, donors=donors))[0]
        assert isinstance(out, Unfillable) and words in out.reason, (donors, out)


def test_collinear_rigid_donors_are_refused():
    full = context(TAKES, "85_02.c3d")
    ctx, gap, _ = cut(full, "LFHD", 300, 420)
    pos = ctx.positions
    i, j, k = (ctx.labels.index(s) for s in ("RFHD", "LBHD", "RBHD"))
    pos[:, k] = 0.5 * (pos[:, i] + pos[:, j])  # RBHD moved onto the line RFHD-LBHD
    out = fill_gaps(ctx, [gap], FillOptions(method="rigid", donors=("RFHD", "LBHD", "RBHD")))[0]
    assert isinstance(out, Unfillable) and "in a line" in out.reason


def test_too_little_spline_support_is_refused():
    full = context(TAKES, "85_02.c3d")
    ctx, gap, _ = cut(full, "LWRA", 300, 360)
    ctx.positions[250:299, gap.marker] = np.nan  # only frame 299 is left within reach before the gap
    out = fill_gaps(ctx, [gap], FillOptions(method="spline"))[0]
    assert isinstance(out, Unfillable)
    assert "only 1 visible frame(s) of LWRA just before the gap" in out.reason
    ctx.positions[285, gap.marker] = full.positions[285, gap.marker]  # a second sample, 15 frames away
    ok = cf.fill_spline(ctx, gap)
    assert (ok.params.support_before, ok.params.support_after) == (2, 8)
    narrow = fill_gaps(ctx, [gap], FillOptions(method="spline", classic=ClassicTuning(spline_support=4)))[0]
    assert isinstance(narrow, Unfillable)  # 4 wanted: frame 285 is beyond a reach of 12


def test_pattern_with_user_donor_follows_that_donor():
    ctx, gap, truth = cut(context(TAKES, "85_12.c3d"), "LFHD", 1500, 1620)
    out = cf.fill_pattern(ctx, gap, FillOptions(donors=("RBHD",)))
    assert out.donors == ("RBHD",) and out.params.donor_chosen_by is DonorChoice.USER
    assert rmse(out.values, truth) < 150
    assert cf.choose_pattern_donor(ctx, gap) == cf.donor_candidates(ctx, gap, "pattern")[0][0]
    scores = [s for _, s in cf.donor_candidates(ctx, gap, "rigid")]
    assert scores == sorted(scores)
    assert set(cf.choose_rigid_donors(ctx, gap)) == {"RFHD", "LBHD", "RBHD"}
    assert len(cf.choose_rigid_donors(ctx, gap, n=4)) == 4


def test_rigid_refuses_to_judge_rigidity_from_a_few_frames():
    """01_01's RBAC-1 is seen for 8 frames only; carrying it through 2623 frames from them is guesswork."""
    ctx = context(TAKES, "01_01.c3d")
    gaps = [g for g in find_gaps(ctx.positions).gaps if ctx.labels[g.marker] == "RBAC-1"]
    assert [g.frames for g in gaps] == [120, 2623]
    # the runners themselves (fill_gaps refuses the 2623-frame gap before any method runs)
    quiet, never = (lambda f, m: None), (lambda: False)
    for out in cf.run_rigid(ctx, gaps, FillOptions(method="rigid"), quiet, never):
        assert isinstance(out, Unfillable) and "only 8 frame(s)" in out.reason
    pattern = cf.run_pattern(ctx, gaps, FillOptions(method="pattern"), quiet, never)
    assert all(p.quality > 100 and "rough estimate" in p.quality_basis for p in pattern if p.gap.frames > 1000)


# ---------------------------------------------------------------- runners


def test_runners_keep_order_report_progress_and_cancel():
    ctx = context(TAKES, "01_01.c3d")
    gaps = find_gaps(ctx.positions).gaps
    full = context(TAKES, "85_12.c3d")
    pos = full.positions.copy()
    cut_gaps = []
    for i, label in enumerate(MARKERS * 5):
        m = full.labels.index(label)
        a = 100 + 200 * i
        pos[a : a + 50, m] = np.nan
        cut_gaps.append(Gap(m, a, a + 50))
    cut_ctx = FillContext(pos, full.labels, full.rate)
    cut_gaps.reverse()  # runners must keep the caller's order, whatever it is
    for method in METHODS:
        seen: list[float] = []
        out = getattr(cf, f"run_{method}")(
            cut_ctx, cut_gaps, FillOptions(), lambda f, s, seen=seen: seen.append(f), lambda: False
        )
        assert [o.gap for o in out] == cut_gaps and all(o.method == method for o in out)
        assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
        calls: list[int] = []

        def cancel(calls=calls):
            calls.append(1)
            return len(calls) > 3

        with pytest.raises(Cancelled):
            getattr(cf, f"run_{method}")(cut_ctx, cut_gaps, FillOptions(), lambda f, s: None, cancel)
        assert len(fill_gaps(ctx, gaps, FillOptions(method=method))) == len(gaps)


@pytest.mark.parametrize("vendor", ["Vicon.c3d", "BTS.c3d"])
def test_every_gap_of_a_vendor_file_with_every_method(vendor):
    ctx = context(VENDORS, vendor, drop_unlabeled=False)
    gaps = find_gaps(ctx.positions).gaps
    assert len(gaps) > 30
    for method in METHODS:
        t0 = time.perf_counter()
        out = fill_gaps(ctx, gaps, FillOptions(method=method))
        took = time.perf_counter() - t0
        record(f"classic_{vendor[:-4]}_{method}", gaps=len(gaps), fill_s=took)
        assert [o.gap for o in out] == gaps
        for o in out:
            assert isinstance(o, (GapFill, Unfillable))
            if isinstance(o, GapFill):
                assert o.values.shape == (o.gap.frames, 3) and np.isfinite(o.values).all()
                assert o.quality is None or np.isfinite(o.quality)
            else:
                assert o.reason
    assert sum(isinstance(o, GapFill) for o in fill_gaps(ctx, gaps, FillOptions(method="rigid"))) > 0


def test_rigid_averages_its_best_donor_sets_by_how_little_the_target_scatters_in_them():
    full = context(TAKES, "85_12.c3d")
    ctx, gap, truth = cut(full, "LWRA", 2000, 2480)  # 4 s of a wrist: the hand's and forearm's markers
    avg = cf.fill_rigid(ctx, gap)
    sets, w = avg.params.donor_sets, np.asarray(avg.params.set_weights)
    assert 2 <= len(sets) <= 3 and w.sum() == pytest.approx(1.0, abs=1e-3) and np.all(np.diff(w) <= 1e-4)
    assert avg.donors[:3] == tuple(sets[0]) and "averaged over" in avg.quality_basis
    # the average is exactly the weighted mean of the sets' own fills (each as chosen donors)
    each = [cf.fill_rigid(ctx, gap, FillOptions(method="rigid", donors=tuple(s))).values for s in sets]
    np.testing.assert_allclose(avg.values, np.tensordot(w, np.array(each), axes=1), atol=1e-3 * w.size)
    one = cf.fill_rigid(ctx, gap, FillOptions(method="rigid", classic=ClassicTuning(rigid_sets=1)))
    assert not one.params.donor_sets and one.donors == tuple(sets[0])
    np.testing.assert_array_equal(one.values, each[0])  # one set: the best set's fill, as before
    print(f"\nLWRA 4 s: best set {rmse(one.values, truth):.1f} mm, average {rmse(avg.values, truth):.1f} mm")


def test_auto_tries_the_best_donor_set_alone():
    full = context(TAKES, "85_12.c3d")
    ctx, gap, _ = cut(full, "RKNE", 2000, 2480)
    opts = FillOptions(method="auto", prior=None, auto=replace(FillOptions().auto, candidates=("rigid", "linear")))
    (o,) = fill_gaps(ctx, [gap], opts)
    assert isinstance(o, GapFill) and o.method == "auto:rigid" and not o.params.donor_sets
