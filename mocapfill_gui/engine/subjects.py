"""Several actors in one take: every fill runs on one subject's markers at a time.

Each method sees a take of one actor (its columns only, canonical labels), so the prior fill
normalises each actor on their own root and matches the database by label, and a donor or
a rigid cluster is never taken from another actor's body. Outcomes are lifted back to the
whole take's marker numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import (
    FillContext,
    FillError,
    FillOptions,
    FillOutcome,
    LazyPoses,
    Partial,
    PoseBlock,
    Unfillable,
)


@dataclass
class SubjectPart:
    """One subject's markers as a take of their own."""

    subject: str
    columns: np.ndarray  # marker indices in the whole take
    ctx: FillContext
    n_markers: int  # markers of the whole take
    _lifted: dict[str, PoseBlock] = field(default_factory=dict, repr=False)

    def local(self, gap: Gap) -> Gap:
        return Gap(int(np.searchsorted(self.columns, gap.marker)), gap.start, gap.stop)

    def lift(self, outcome: FillOutcome, gap: Gap) -> FillOutcome:
        """``outcome`` of ``self.local(gap)`` expressed for ``gap`` of the whole take."""
        if isinstance(outcome, Unfillable):
            return replace(outcome, gap=gap)
        trace = outcome.neighbours
        if trace is not None and trace.block is not None:  # each solve's poses lifted once, still shared
            block = self._lifted.get(trace.block.key)
            if block is None:
                n, k = trace.block.poses.shape[:2]
                poses = np.full((n, k, self.n_markers, 3), np.nan, np.float32)
                poses[:, :, self.columns] = trace.block.poses
                block = self._lifted[trace.block.key] = PoseBlock(trace.block.start, poses, trace.block.key)
            trace = replace(trace, poses=None, block=block)
        elif trace is not None and trace.posing is not None:  # poses made when shown: lifted then
            trace = replace(trace, posing=_LiftedPoses(trace.posing, self.columns, self.n_markers))
        group = f"{self.subject}:{outcome.group}" if outcome.group and self.subject else outcome.group
        return replace(outcome, gap=gap, neighbours=trace, group=group, subject=self.subject or outcome.subject)

    def options(self, options: FillOptions, whole: FillContext) -> FillOptions:
        """``options`` with user donors named as this subject's canonical labels.

        Raises ``FillError`` when donors were chosen and none belongs to this subject.
        """
        if not options.donors:
            return options
        mine = {whole.name_of(int(m)): whole.labels[int(m)] for m in self.columns}
        mine.update({whole.labels[int(m)]: whole.labels[int(m)] for m in self.columns})
        donors = tuple(mine[d] for d in options.donors if d in mine)
        if not donors:
            raise FillError(f"the donors chosen ({', '.join(options.donors)}) are not markers of {self.subject}")
        return replace(options, donors=donors)


@dataclass(frozen=True)
class _LiftedPoses:
    """A subject's poses left for later (``api.LazyPoses``), made for the whole take's markers."""

    posing: LazyPoses
    columns: np.ndarray
    n_markers: int

    @property
    def key(self) -> str:
        return self.posing.key

    def __call__(self) -> PoseBlock:
        own = self.posing()
        n, k = own.poses.shape[:2]
        poses = np.full((n, k, self.n_markers, 3), np.nan, np.float32)
        poses[:, :, self.columns] = own.poses
        return PoseBlock(own.start, poses, own.key)


def split_by_subject(ctx: FillContext) -> list[SubjectPart]:
    """One part per subject; a take of one subject (or none) is one part, the take itself."""
    names = ctx.subject_names
    if len(names) <= 1:
        return [SubjectPart(names[0] if names else "", np.arange(ctx.n_markers), ctx, ctx.n_markers)]
    subjects = np.asarray(ctx.subjects)
    parts = []
    for s in names:
        cols = np.flatnonzero(subjects == s)
        sub = replace(ctx.select(cols.tolist()), names=tuple(ctx.name_of(int(i)) for i in cols))
        parts.append(SubjectPart(s, cols, sub, ctx.n_markers))
    return parts


Runner = Callable[
    [FillContext, list[Gap], FillOptions, Callable[[float, str], None], Partial | None], list[FillOutcome]
]


def fill_per_subject(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Callable[[float, str], None],
    run: Runner,
    partial: Partial | None = None,
) -> list[FillOutcome]:
    """``run`` once per subject that has gaps; outcomes in the order of ``gaps``. Partial results
    of each subject's run reach ``partial`` lifted to the whole take, like the outcomes."""
    parts = split_by_subject(ctx)
    if len(parts) == 1:
        return run(ctx, gaps, options, progress, partial)
    owner = np.empty(ctx.n_markers, dtype=np.int64)
    for i, part in enumerate(parts):
        owner[part.columns] = i
    todo = [(part, [g for g in gaps if owner[g.marker] == i]) for i, part in enumerate(parts)]
    todo = [(part, mine) for part, mine in todo if mine]
    done: dict[Gap, FillOutcome] = {}
    for n, (part, mine) in enumerate(todo):
        label = part.subject or "markers of no subject"

        def report(fraction: float, message: str, n=n, label=label) -> None:
            progress((n + min(max(fraction, 0.0), 1.0)) / len(todo), f"{label}: {message}")

        try:
            opts = part.options(options, ctx)
        except FillError as e:
            done.update({g: Unfillable(g, options.method, e.problem) for g in mine})
            continue
        local = [part.local(g) for g in mine]
        whole_gap = dict(zip(local, mine))

        def lifted(outcomes, settled, part=part, whole_gap=whole_gap) -> None:
            if partial is not None:
                partial([part.lift(o, whole_gap[o.gap]) for o in outcomes], [whole_gap[g] for g in settled])

        for g, out in zip(mine, run(part.ctx, local, opts, report, lifted if partial is not None else None)):
            done[g] = part.lift(out, g)
    return [done[g] for g in gaps]
