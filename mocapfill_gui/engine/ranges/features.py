"""What an error range rests on: the facts about one fill that are known when it is made.

The same function describes a fill when a calibration table is learned (where the fill's
true error is known) and when a range is stated for a real gap (where it is not), so the
table is keyed by exactly what the fill can see: the method, the gap's length and how far
its frames lie from visible data, the size of the group that vanished together, the
marker's place on the body (how much it moves relative to the take's other markers: hands,
fingers and feet far more than the trunk), k, the method's own estimate and the errors of
the local tests behind it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillContext, FillOutcome, GapFill
from mocapfill_gui.engine.grouping import group_gaps

METHODS = ("auto", "prior", "rigid", "pattern", "spline", "linear")


@dataclass(frozen=True)
class FillFacts:
    """One fill as a range sees it. Lengths are in the take's units, times in seconds."""

    method: str  # the family the user picked: one of ``METHODS``
    chosen: str  # what made the values ("rigid" for auto:rigid, "average" for a blend)
    seconds: float  # the gap's length
    reach_s: float  # the longest time from a frame of the gap to a visible sample of its marker
    one_sided: bool  # the marker is seen on one side of the gap only
    group_size: int  # gaps that vanished together with this one (1 = alone)
    group_seconds: float  # the group's span
    estimate: float | None  # the method's own estimate for this marker (``GapFill.quality``)
    group_estimate: float | None  # the method's figure for the whole group
    tests: tuple[float, ...]  # RMS errors of the local tests of this marker (hidden nearby)
    k: int | None  # neighbours of the prior, where the fill used it
    mobility: float  # the marker's typical speed over the take's median marker speed
    local_speed: float  # its speed just around the gap over the take's median marker speed
    to_mm: float  # the take's length unit in mm
    chord: float | None = None  # how far a steady turn between the border velocities bows off the chord

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d["tests"] = list(self.tests)
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> FillFacts:
        return cls(**{**d, "tests": tuple(float(t) for t in d["tests"])})


class Motion:
    """Per marker of one take: how fast it typically moves, relative to the take's median marker,
    and its speed around any stretch of frames (the marker's place on the body, measured)."""

    SAMPLE = 4000  # frame steps the typical speeds are measured on (spread over the take)

    def __init__(self, positions: np.ndarray, rate: float):
        self._positions, self._rate = positions, rate
        n = positions.shape[0]
        at = np.unique(np.linspace(0, max(n - 2, 0), min(self.SAMPLE, max(n - 1, 0))).astype(int))
        step = np.linalg.norm(positions[at + 1] - positions[at], axis=2) * rate if at.size else np.zeros((0, 0))
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a marker never seen twice in a row
            typical = np.nanmedian(step, axis=0) if step.size else np.full(positions.shape[1], np.nan)
        ref = np.nanmedian(typical) if np.isfinite(typical).any() else np.nan
        self.reference = float(ref) if np.isfinite(ref) and ref > 0 else 1.0
        self.typical = np.where(np.isfinite(typical), typical / self.reference, 1.0)

    def mobility(self, marker: int) -> float:
        return float(self.typical[marker])

    def around(self, gap: Gap) -> float:
        """RMS speed of the marker over a stretch as long as the gap (at least 6 frames) on each
        side, relative to the take's median marker speed (its typical figure where unseen)."""
        n = max(gap.frames, 6)
        col = self._positions[:, gap.marker]
        a, b = max(gap.start - n, 0), min(gap.stop + n, col.shape[0])
        steps = [
            np.linalg.norm(np.diff(col[lo:hi], axis=0), axis=1) * self._rate
            for lo, hi in ((a, gap.start), (gap.stop, b))
        ]
        near = np.concatenate(steps)
        near = near[np.isfinite(near)]
        return float(np.sqrt(np.mean(near**2)) / self.reference) if near.size else self.mobility(gap.marker)


def groups_of(gaps: Iterable[Gap], subjects: Sequence[str] = ()) -> dict[Gap, tuple[Gap, ...]]:
    """Each gap's group (``grouping.group_gaps``, per actor as the review and auto group them)."""
    by_subject: dict[str, list[Gap]] = {}
    for g in gaps:
        by_subject.setdefault(subjects[g.marker] if g.marker < len(subjects) else "", []).append(g)
    out: dict[Gap, tuple[Gap, ...]] = {}
    for mine in by_subject.values():
        for gr in group_gaps(mine):
            members = tuple(gr.gaps)
            out.update((g, members) for g in members)
    return out


CHORD_FRAMES = 3  # frames each side of a gap its border velocities are measured over


def chord_bow(column: np.ndarray, gap: Gap) -> float | None:
    """|v_after - v_before| x length / 8: the largest distance from the straight line between a
    gap's borders of a path whose velocity turns steadily from the one seen before the gap to
    the one seen after. A short gap's error is set by that turn (measured on the shared takes:
    it explains most of what a linear fill of 0.25 s gets wrong); None where a side has no
    visible frames to measure it on."""
    for w in (CHORD_FRAMES, 1):
        a, b = gap.start - 1 - w, gap.stop + w
        if a < 0 or b >= column.shape[0]:
            continue
        before, after = column[a : gap.start], column[gap.stop : b + 1]
        if np.isfinite(before).all() and np.isfinite(after).all():
            v0 = (before[-1] - before[0]) / w
            v1 = (after[-1] - after[0]) / w
            return float(np.linalg.norm(v1 - v0) * gap.frames / 8.0)
    return None


def _seen_sides(visible: np.ndarray, gap: Gap) -> tuple[bool, bool]:
    col = visible[:, gap.marker]
    return bool(col[: gap.start].any()), bool(col[gap.stop :].any())


def _reach(frames: int, before: bool, after: bool) -> int:
    if before and after:
        return (frames + 1) // 2
    return frames


def group_figure(fills: Sequence[GapFill]) -> float | None:
    """A group's figure as the review shows it: auto's own group score where it has one, else
    the frame-weighted RMS of the members' estimates (None if any has none)."""
    own = fills[0].auto.group_quality if fills and fills[0].auto is not None else None
    if own is not None and all(f.auto is not None and f.auto.group_quality is not None for f in fills):
        return float(own)
    sq = n = 0.0
    for f in fills:
        if f.quality is None or not np.isfinite(f.quality):
            return None
        sq += f.quality**2 * f.gap.frames
        n += f.gap.frames
    return float(np.sqrt(sq / n)) if n else None


def describe(
    outcomes: Sequence[FillOutcome],
    ctx: FillContext,
    groups: Mapping[Gap, tuple[Gap, ...]] | None = None,
    motion: Motion | None = None,
) -> dict[Gap, FillFacts]:
    """The facts of every fill in ``outcomes`` (filled in ``ctx``, the take with its gaps
    missing). ``groups``: each gap's group, if the caller knows it (the review); by default
    the outcomes' own gaps grouped as auto groups them."""
    fills = {o.gap: o for o in outcomes if isinstance(o, GapFill)}
    if groups is None:
        groups = groups_of([o.gap for o in outcomes], ctx.subjects)
    motion = motion or Motion(ctx.positions, ctx.rate)
    visible = ~np.isnan(ctx.positions).any(axis=2)
    out: dict[Gap, FillFacts] = {}
    for g, o in fills.items():
        members = groups.get(g, (g,))
        mates = [fills[h] for h in members if h in fills]
        before, after = _seen_sides(visible, g)
        tests = tuple(float(t.error) for t in o.evidence.tests) if o.evidence is not None else ()
        k = getattr(o.params, "k", None)  # the prior's (PriorParams), also when auto chose it
        span = max(h.stop for h in members) - min(h.start for h in members)
        out[g] = FillFacts(
            method=o.ref.asked,
            chosen=o.ref.chosen,
            seconds=g.frames / ctx.rate,
            reach_s=_reach(g.frames, before, after) / ctx.rate,
            one_sided=not (before and after),
            group_size=len(members),
            group_seconds=span / ctx.rate,
            estimate=None if o.quality is None or not np.isfinite(o.quality) else float(o.quality),
            group_estimate=group_figure(mates) if len(mates) == len(members) else None,
            tests=tests,
            k=int(k) if isinstance(k, (int, np.integer)) else None,
            mobility=motion.mobility(g.marker),
            local_speed=motion.around(g),
            to_mm=float(ctx.to_mm),
            chord=chord_bow(ctx.positions[:, g.marker], g),
        )
    return out
