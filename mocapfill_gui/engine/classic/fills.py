"""The gap fills technicians already know: linear, cubic spline, pattern and rigid-body.

Every per-gap function returns a ``GapFill`` with a measured quality estimate, or raises
``FillError`` saying why the gap cannot be filled that way; a refusal is better than a
plausible-looking curve nobody can trust. Only visible samples are ever used as support
or donors, so results never depend on the order in which gaps are filled.

Rigid-body fill carries the target's position in the donors' rigid frame (Kabsch, no
reflection) from each border and blends the two across the gap. Weighting that offset to
the frames right at the border (0.02 s) beat a 0.25-1 s window mean on cut gaps (median
3.7 vs 6.6-7.5 mm on 0.25 s gaps, equal on long ones) and makes the fill join the data.
Quality estimates, checked against the truth on the cut gaps of tests/test_classic_fills.py,
have median estimate/true ratios of 1.1-1.4 and are within a factor 3 in ~90% of gaps.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.interpolate import CubicSpline

from mocapfill_gui.core.gaps import Gap, runs
from mocapfill_gui.engine.api import (
    Cancel,
    Cancelled,
    Evidence,
    FillContext,
    FillError,
    FillOptions,
    FillOutcome,
    GapFill,
    LocalTest,
    Partial,
    Progress,
    Unfillable,
)
from mocapfill_gui.engine.classic.donors import (
    MIN_SCORE_FRAMES,
    TakeView,
    borders,
    check_gap,
    non_collinear,
    rigid_sets,
    score_donors,
    side_frames,
)
from mocapfill_gui.engine.classic.quality import (
    RIGID_DRIFT_SHARE,
    RIGID_SCATTER_S,
    evidence,
    holdout_quality,
    rigid_quality,
    rigid_uncalibrated,
)
from mocapfill_gui.engine.fill_meta import (
    DonorChoice,
    Family,
    FillParams,
    LinearParams,
    MethodRef,
    PatternParams,
    RigidParams,
    SplineParams,
)
from mocapfill_gui.engine.rigid_fit import rigid_fit

MIN_SPLINE_SUPPORT = 2
SPLINE_REACH = 3  # support is looked for within SPLINE_REACH * spline_support frames of a border
RIGID_DONORS = 3
RIGID_WINDOW_S = 1.0  # visible time next to each border on which rigidity is judged
RIGID_TAU_S = 0.02  # the carried offset is weighted to the frames this close to the border
MIN_RIGID_FIT_S = 0.1  # less shared visible time than this cannot show that a cluster is rigid
RIGID_SET_RATIO = 2.0  # a further donor set joins the average only if it scatters at most this x the best
NOT_ESTIMATED = "not estimated (only the values were asked for)"
PARTIAL_EVERY_S = 0.25  # a long run hands over what it has at this pace


# ---------------------------------------------------------------- shared pieces


def _spans(mask: np.ndarray, offset: int) -> str:
    spans = runs(mask)
    text = ", ".join(f"{a + offset}" if b - a == 1 else f"{a + offset}..{b - 1 + offset}" for a, b in spans[:3])
    return text + (", ..." if len(spans) > 3 else "")


def _both_borders(view: TakeView, gap: Gap, what: str) -> tuple[int, int]:
    b, a = borders(view, gap)
    name = view.label(gap.marker)
    if b is None:
        where = (
            "gap touches the start of the take" if gap.start == 0 else f"{name} is not visible anywhere before the gap"
        )
        raise FillError(f"{where}: {what} needs visible {name} samples on both sides")
    if a is None:
        where = (
            "gap touches the end of the take"
            if gap.stop == view.n_frames
            else f"{name} is not visible anywhere after the gap"
        )
        raise FillError(f"{where}: {what} needs visible {name} samples on both sides")
    return b, a


def _blend(frames: np.ndarray, b: int | None, a: int | None) -> np.ndarray:
    """Weight of the after-side (0 at the before border, 1 at the after border)."""
    if b is None:
        return np.ones(frames.size)
    if a is None:
        return np.zeros(frames.size)
    return (frames - b) / float(a - b)


def _result(
    gap: Gap,
    values: np.ndarray,
    params: FillParams,
    donors: tuple[str, ...],
    quality,
    basis: str,
    ev: Evidence | None = None,
) -> GapFill:
    """``ev``: the hold-outs behind ``quality`` (None: the estimate is no hold-out, or none was made)."""
    values = np.asarray(values, dtype=float)
    if values.shape != (gap.frames, 3) or not np.isfinite(values).all():
        raise FillError(f"{params.METHOD} fill produced unusable values for this gap (numerically unstable support)")
    ref = MethodRef.of(params.METHOD, Family.CLASSIC)
    return GapFill(gap, values, ref, params, donors, quality, basis, evidence=ev)


def _user_donors(view: TakeView, gap: Gap, labels: tuple[str, ...], method: str) -> list[int]:
    idx = [view.index(s) for s in labels]
    if gap.marker in idx:
        raise FillError(f"{view.label(gap.marker)} cannot be its own donor")
    if len(set(idx)) != len(idx):
        raise FillError(f"a donor is listed twice for the {method} fill")
    b, a = borders(view, gap)
    lo = gap.start if b is None else b
    hi = gap.stop if a is None else a + 1
    for m in idx:
        hidden = ~view.visible[lo:hi, m]
        if hidden.any():
            raise FillError(
                f"donor {view.label(m)} is not visible throughout the gap "
                f"(missing in frames {_spans(hidden, lo + view.first_frame)}); "
                f"a {method} fill needs its donors visible from border to border"
            )
    return idx


def _hinted(view: TakeView, gap: Gap, options: FillOptions, method: str) -> list[int] | None:
    """Donors suggested for this marker (``ClassicTuning.hints``) if they serve this gap.

    Auto's hidden-stretch tests pass the donors its fill of the real gap chose, so a test
    measures the fill it stands for, and skips the donor search that dominates its cost."""
    for marker, labels in options.classic.hints:
        if marker == gap.marker and labels:
            try:
                return _user_donors(view, gap, tuple(labels), method)
            except FillError:
                return None
    return None


# ---------------------------------------------------------------- linear


def _linear_values(track: np.ndarray, b: int, a: int, start: int, stop: int) -> np.ndarray:
    w = _blend(np.arange(start, stop), b, a)[:, None]
    return track[b] + w * (track[a] - track[b])


def _fill_linear(view: TakeView, gap: Gap, options: FillOptions) -> GapFill:
    check_gap(view, gap)
    b, a = _both_borders(view, gap, "linear interpolation")
    track = view.positions[:, gap.marker]
    values = _linear_values(track, b, a, gap.start, gap.stop)
    if options.values_only:
        return _result(gap, values, LinearParams(int(b), int(a)), (), None, NOT_ESTIMATED)
    tests: list[LocalTest] = []
    q, basis, held = holdout_quality(
        view,
        gap.marker,
        view.visible[:, gap.marker],
        a - b - 1,
        1,
        (a + b) / 2,
        lambda s, e: _linear_values(track, s - 1, e, s, e),
        2.0,
        "linear interpolation",
        tests,
    )
    ev = evidence("linear", tests, a - b - 1)
    return _result(gap, values, LinearParams(int(b), int(a), held), (), q, basis, ev)


# ---------------------------------------------------------------- cubic spline


def _spline_support(vis: np.ndarray, b: int, a: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` visible frames nearest each border, within ``SPLINE_REACH * k`` frames of it.

    Flickering markers leave only short islands of samples next to their gaps; those are
    real data and worth fitting through, but samples further away describe other motion.
    """
    reach = SPLINE_REACH * k
    lo = max(0, b - reach + 1)
    before = (np.flatnonzero(vis[lo : b + 1]) + lo)[-k:]
    after = (np.flatnonzero(vis[a : a + reach]) + a)[:k]
    return before, after


def _spline_values(track: np.ndarray, support: np.ndarray, start: int, stop: int) -> np.ndarray:
    return CubicSpline(support, track[support], axis=0)(np.arange(start, stop))


def _spline_tests(track: np.ndarray, starts: list[int], length: int, pad: int) -> list[np.ndarray]:
    """The hold-out splines of several stretches of one length as one spline with 3 columns per
    stretch: their supports are the same frames relative to each start, and integer frame numbers
    shift exactly, so each column is to the bit the spline ``_spline_values`` makes on its own
    (tested), at one construction instead of one per stretch."""
    rel = np.concatenate((np.arange(-pad, 0), np.arange(length, length + pad)))
    ys = np.concatenate([track[s + rel] for s in starts], axis=1)  # (support, 3 * stretches)
    got = CubicSpline(rel, ys, axis=0)(np.arange(length))
    return [got[:, 3 * i : 3 * i + 3] for i in range(len(starts))]


def _fill_spline(view: TakeView, gap: Gap, options: FillOptions) -> GapFill:
    check_gap(view, gap)
    b, a = _both_borders(view, gap, "a spline")
    k = max(MIN_SPLINE_SUPPORT, int(options.classic.spline_support))
    vis = view.visible[:, gap.marker]
    before, after = _spline_support(vis, b, a, k)
    name = view.label(gap.marker)
    for side, got in (("before", before), ("after", after)):
        if got.size < MIN_SPLINE_SUPPORT:
            raise FillError(
                f"only {got.size} visible frame(s) of {name} just {side} the gap; a spline needs at least "
                f"{MIN_SPLINE_SUPPORT} on each side (try linear)"
            )
    track = view.positions[:, gap.marker]
    support = np.concatenate((before, after))
    values = _spline_values(track, support, gap.start, gap.stop)
    params = SplineParams(int(before.size), int(after.size), k)
    if options.values_only:
        return _result(gap, values, params, (), None, NOT_ESTIMATED)
    pad = int(min(before.size, after.size))

    def test(s: int, e: int) -> np.ndarray:
        return _spline_values(track, np.concatenate((np.arange(s - pad, s), np.arange(e, e + pad))), s, e)

    def tests(starts: list[int], length: int) -> list[np.ndarray]:
        return _spline_tests(track, starts, length, pad)

    kept: list[LocalTest] = []
    q, basis, held = holdout_quality(
        view, gap.marker, vis, a - b - 1, pad, (a + b) / 2, test, 2.0, "this spline", kept, fill_many=tests
    )
    ev = evidence("spline", kept, a - b - 1)
    return _result(gap, values, replace(params, holdout=held), (), q, basis, ev)


# ---------------------------------------------------------------- pattern


def _pattern_values(
    track: np.ndarray, donor: np.ndarray, b: int | None, a: int | None, start: int, stop: int
) -> np.ndarray:
    f = np.arange(start, stop)
    off_b = track[b] - donor[b] if b is not None else track[a] - donor[a]
    off_a = track[a] - donor[a] if a is not None else off_b
    return donor[f] + off_b + _blend(f, b, a)[:, None] * (off_a - off_b)


def _pattern_donor(view: TakeView, gap: Gap) -> int:
    ranked = score_donors(view, gap, "pattern")
    if not ranked:
        raise FillError(
            f"no other marker is visible through the whole gap and next to it, so there is no donor "
            f"whose shape {view.label(gap.marker)} could follow"
        )
    return ranked[0][0]


def _fill_pattern(view: TakeView, gap: Gap, options: FillOptions) -> GapFill:
    check_gap(view, gap)
    b, a = borders(view, gap)
    if options.donors:
        if len(options.donors) != 1:
            raise FillError(f"a pattern fill follows exactly one donor; {len(options.donors)} were given")
        donor = _user_donors(view, gap, tuple(options.donors), "pattern")[0]
        chosen_by = DonorChoice.USER
    else:
        hinted = _hinted(view, gap, options, "pattern")
        donor = hinted[0] if hinted else _pattern_donor(view, gap)
        chosen_by = DonorChoice.HINT if hinted else DonorChoice.AUTO
    track, dtrack = view.positions[:, gap.marker], view.positions[:, donor]
    values = _pattern_values(track, dtrack, b, a, gap.start, gap.stop)
    params = PatternParams(chosen_by, b is None or a is None)
    if options.values_only:
        return _result(gap, values, params, (view.label(donor),), None, NOT_ESTIMATED)
    both = view.visible[:, gap.marker] & view.visible[:, donor]
    if b is not None and a is not None:
        length, centre = a - b - 1, (a + b) / 2

        def test(s: int, e: int) -> np.ndarray:
            return _pattern_values(track, dtrack, s - 1, e, s, e)
    else:  # one-sided: test a constant offset carried from one border
        length, centre = gap.frames, (gap.start + gap.stop) / 2
        side_b = b is not None

        def test(s: int, e: int) -> np.ndarray:
            return _pattern_values(track, dtrack, s - 1 if side_b else None, None if side_b else e, s, e)

    tests: list[LocalTest] = []
    q, basis, held = holdout_quality(
        view, gap.marker, both, length, 1, centre, test, 1.0, f"a pattern fill from {view.label(donor)}", tests
    )
    ev = evidence(f"pattern from {view.label(donor)}", tests, length)
    return _result(gap, values, replace(params, holdout=held), (view.label(donor),), q, basis, ev)


# ---------------------------------------------------------------- rigid body


def _rigid_donors(view: TakeView, gap: Gap, n: int, count: int = 1) -> list[tuple[list[int], float]]:
    """The ``count`` best donor sets of ``n`` markers, with their scatter (best first)."""
    ranked = [m for m, _ in score_donors(view, gap, "rigid")]
    name = view.label(gap.marker)
    if len(ranked) < 3:
        raise FillError(
            f"only {len(ranked)} other marker(s) are visible through the whole gap and next to it; "
            f"a rigid-body fill of {name} needs 3 on its segment"
        )
    chosen = rigid_sets(view, gap, ranked, n, count)
    if not chosen:
        raise FillError(
            f"no {n} of the markers visible through the gap are both spread out (not in a line) and seen "
            f"with {name} next to the gap, so no rigid segment can be fitted"
        )
    return chosen


def _side_offset(local: np.ndarray, frames: np.ndarray, border: int, tau: float) -> np.ndarray:
    w = np.exp(-np.abs(frames - border) / tau)
    return (w[:, None] * local).sum(axis=0) / w.sum()


def _rigid_values(view: TakeView, gap: Gap, donors: list[int]) -> tuple[np.ndarray, float, dict]:
    """Fill values, RMS fit residual and details of a rigid-body fill from ``donors``."""
    b, a = borders(view, gap)
    fb, fa = side_frames(view, gap, donors, view.frames(RIGID_WINDOW_S))
    fit = np.concatenate((fb, fa))
    gap_f = np.arange(gap.start, gap.stop)
    pos = view.positions
    ref = pos[b if b is not None else a, donors]
    r, t = rigid_fit(ref, pos[np.concatenate((fit, gap_f))][:, donors])
    local = np.einsum("fji,fj->fi", r[: fit.size], pos[fit, gap.marker] - t[: fit.size])
    tau = max(1e-6, RIGID_TAU_S * view.rate)
    offsets, resid = {}, []
    for side, frames, border, part in (("before", fb, b, local[: fb.size]), ("after", fa, a, local[fb.size :])):
        if border is None or frames.size == 0:
            continue
        offsets[side] = _side_offset(part, frames, border, tau)
        resid.append(part - part.mean(axis=0))
    ob = offsets["before"] if "before" in offsets else offsets["after"]
    oa = offsets.get("after", ob)
    w = _blend(gap_f, b if "before" in offsets else None, a if "after" in offsets else None)[:, None]
    off = (1 - w) * ob + w * oa
    values = np.einsum("fij,fj->fi", r[fit.size :], off) + t[fit.size :]
    res = np.concatenate(resid)
    rms = float(np.sqrt(np.mean(np.sum(res**2, axis=1)))) if len(res) > 1 else 0.0
    details = {"fit_frames": int(fit.size), "offset_drift": float(np.linalg.norm(oa - ob)), "sides": sorted(offsets)}
    return values, rms, details


def _weighted(view: TakeView, gap: Gap, sets: list[list[int]], scatter: list[float]) -> tuple[np.ndarray, float, dict]:
    """The fills of several donor sets (best first) averaged, each weighted by 1 / its scatter^2
    around the gap; a further set joins only where it was seen long enough to be judged and
    scatters at most RIGID_SET_RATIO x the best (a head is not carried by the trunk).

    On 36 cuts a row of benchmarks/accuracy.py, three sets against the best one alone: one
    marker 0.25 / 2 / 4 s 6.2 -> 5.5, 23.7 -> 21.2, 18.0 -> 14.9 mm (1 s 13.8 -> 14.0), left
    leg 2 s 286 -> 267, head 1 s 42.2 -> 40.5, scattered 32.8 -> 31.6; no ratio: 5.3, 21.0,
    14.5; four sets: 5.3, 22.2, 15.4."""
    need = max(MIN_SCORE_FRAMES, view.frames(MIN_RIGID_FIT_S))
    values, rms, details = _rigid_values(view, gap, sets[0])
    if details["fit_frames"] < need:
        return values, rms, details
    fills, weights, used = [(values, rms, details)], [scatter[0]], [sets[0]]
    for d, sc in zip(sets[1:], scatter[1:]):
        if sc > RIGID_SET_RATIO * scatter[0]:
            continue  # not worth its fill: it stays out whatever it gives
        got = _rigid_values(view, gap, d)
        if got[2]["fit_frames"] >= need:
            fills.append(got)
            weights.append(sc)
            used.append(d)
    if len(fills) == 1:
        return values, rms, details
    w = 1.0 / np.maximum(np.asarray(weights), 1e-9) ** 2
    w /= w.sum()
    details = dict(
        details,
        offset_drift=float(w @ [f[2]["offset_drift"] for f in fills]),
        donor_sets=[[view.label(m) for m in d] for d in used],
        set_weights=[round(float(v), 4) for v in w],
    )
    return np.tensordot(w, np.array([f[0] for f in fills]), axes=1), float(w @ [f[1] for f in fills]), details


def _fill_rigid(view: TakeView, gap: Gap, options: FillOptions) -> GapFill:
    check_gap(view, gap)
    b, a = borders(view, gap)
    if options.donors:
        if len(options.donors) < 3:
            raise FillError(f"a rigid-body fill needs at least 3 donors; {len(options.donors)} were given")
        sets = [_user_donors(view, gap, tuple(options.donors), "rigid-body")]
        if not non_collinear(view.positions[b if b is not None else a, sets[0]]):
            raise FillError("the chosen donors are (nearly) in a line, which cannot fix the segment's rotation")
        chosen_by, scatter = DonorChoice.USER, [1.0]
    else:
        n = max(3, options.classic.rigid_donors)
        hinted = _hinted(view, gap, options, "rigid-body")
        if hinted is not None and len(hinted) >= 3 and non_collinear(view.positions[b if b is not None else a, hinted]):
            chosen_by, sets, scatter = DonorChoice.HINT, [hinted], [1.0]  # auto's tests: the real fill's donors
        else:
            found = _rigid_donors(view, gap, n, max(1, options.classic.rigid_sets))
            chosen_by, sets, scatter = DonorChoice.AUTO, [d for d, _ in found], [sc for _, sc in found]
    values, rms, det = _weighted(view, gap, sets, scatter)
    need = max(MIN_SCORE_FRAMES, view.frames(MIN_RIGID_FIT_S))
    if det["fit_frames"] < need:
        raise FillError(
            f"{view.label(gap.marker)} is seen together with its donors in only {det['fit_frames']} frame(s) next to "
            f"the gap; at least {need} are needed to tell whether they move as one rigid segment"
        )
    quality = rigid_quality(rms, det["offset_drift"], gap.frames, view.rate)
    several = f", averaged over {len(det['donor_sets'])} donor sets" if "donor_sets" in det else ""
    basis = (
        f"RMS scatter of {view.label(gap.marker)} in the donors' rigid frame over the {det['fit_frames']} "
        f"visible frames next to the gap (in part for a gap under {RIGID_SCATTER_S:g} s, which its borders "
        f"hold), combined with {RIGID_DRIFT_SHARE:g} x the change of its carried offset from one border to the "
        f"other, as calibrated{several}"
    )
    params = RigidParams(
        chosen_by,
        det["fit_frames"],
        det["offset_drift"],
        tuple(det["sides"]),
        rms,
        rigid_uncalibrated(rms, det["offset_drift"]),
        tuple(tuple(d) for d in det.get("donor_sets", ())),
        tuple(det.get("set_weights", ())),
    )
    names = params.donor_sets or ((*(view.label(m) for m in sets[0]),),)
    donors = tuple(dict.fromkeys(lab for d in names for lab in d))  # the best set's first
    return _result(gap, values, params, donors, quality, basis)


# ---------------------------------------------------------------- public API


def _options(options: FillOptions | None) -> FillOptions:
    return options if options is not None else FillOptions()


def fill_linear(ctx: FillContext, gap: Gap, options: FillOptions | None = None) -> GapFill:
    """Straight line between the visible samples that border the gap."""
    return _fill_linear(TakeView.of(ctx), gap, _options(options))


def fill_spline(ctx: FillContext, gap: Gap, options: FillOptions | None = None) -> GapFill:
    """Cubic spline through up to ``options.spline_support`` visible frames on each side."""
    return _fill_spline(TakeView.of(ctx), gap, _options(options))


def fill_pattern(ctx: FillContext, gap: Gap, options: FillOptions | None = None) -> GapFill:
    """Donor trajectory plus the border offsets blended linearly across the gap."""
    return _fill_pattern(TakeView.of(ctx), gap, _options(options))


def fill_rigid(ctx: FillContext, gap: Gap, options: FillOptions | None = None) -> GapFill:
    """Target carried by a rigid cluster of three or more donors visible through the gap."""
    return _fill_rigid(TakeView.of(ctx), gap, _options(options))


def choose_pattern_donor(ctx: FillContext, gap: Gap) -> str:
    view = TakeView.of(ctx)
    check_gap(view, gap)
    return view.label(_pattern_donor(view, gap))


def choose_rigid_donors(ctx: FillContext, gap: Gap, n: int = RIGID_DONORS) -> tuple[str, ...]:
    view = TakeView.of(ctx)
    check_gap(view, gap)
    return tuple(view.label(m) for m in _rigid_donors(view, gap, max(3, n))[0][0])


def donor_candidates(ctx: FillContext, gap: Gap, method: str) -> list[tuple[str, float]]:
    """Donors the GUI can offer, best first, with their score (RMS, take units, lower is better).

    Pattern: how much the offset to the target wandered near the gap; rigid: how much the
    distance to the target varied. Methods without donors get an empty list.
    """
    if method not in ("pattern", "rigid"):
        return []
    view = TakeView.of(ctx)
    check_gap(view, gap)
    return [(view.label(m), s) for m, s in score_donors(view, gap, method)]


def _runner(method: str, fill_one):
    def run(
        ctx: FillContext,
        gaps: list[Gap],
        options: FillOptions,
        progress: Progress,
        cancel: Cancel,
        partial: Partial | None = None,
    ) -> list[FillOutcome]:
        view = TakeView.of(ctx)
        out: list[FillOutcome] = []
        handed = 0
        last_t = handed_t = time.monotonic()
        for i, gap in enumerate(gaps):
            if cancel():
                raise Cancelled()
            try:
                out.append(fill_one(view, gap, options))
            except FillError as e:
                out.append(Unfillable(gap, method, str(e)))
            now = time.monotonic()
            if now - last_t > 0.1 or i + 1 == len(gaps):
                progress((i + 1) / len(gaps), f"{method}: gap {i + 1} of {len(gaps)}")
                last_t = now
            if partial is not None and now - handed_t > PARTIAL_EVERY_S and i + 1 < len(gaps):
                partial(out[handed:], [o.gap for o in out[handed:]])
                handed, handed_t = len(out), now
        return out

    run.__name__ = f"run_{method}"
    run.__doc__ = f"Fill each gap with the {method} method; one GapFill or Unfillable per gap, in order."
    return run


run_linear = _runner("linear", _fill_linear)
run_spline = _runner("spline", _fill_spline)
run_pattern = _runner("pattern", _fill_pattern)
run_rigid = _runner("rigid", _fill_rigid)

__all__ = [
    "choose_pattern_donor",
    "choose_rigid_donors",
    "donor_candidates",
    "fill_linear",
    "fill_pattern",
    "fill_rigid",
    "fill_spline",
    "run_linear",
    "run_pattern",
    "run_rigid",
    "run_spline",
]
