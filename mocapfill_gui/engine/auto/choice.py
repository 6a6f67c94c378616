"""Method ``auto``: per gap group, the method that best recovers visible data hidden nearby.

Gaps that vanish together are one group (``grouping``). For each group the same pattern of
missing samples is laid over nearby frames where those markers were seen (four test
rounds: near and further out, before and after), every candidate method fills the hidden
stretch, and the method with the smallest mean error on that known truth, together with
its own quality estimate, fills the real gap.

The work is staged so a technician sees results early and the costly method runs only
where it can matter:

1. the cheap (classic) methods are tested and fill the real gaps, batch by batch of groups
   (the first batch is small), and each group's best classic fill is handed over at once;
2. the costly method (the prior) fills the real gaps; its own quality estimate, calibrated
   against measured errors, tells where it cannot beat the best classic fill even with
   favourable tests, and those groups are settled without testing it;
3. the prior is tested, in growing batches of the remaining groups, and where it wins its
   fill replaces the classic one.

Test runs hide samples in one private copy of the take and put them back afterwards, and
the prior is resolved once per test round (the take's own frames with that round's test
stretches hidden), so indexes are shared across batches and across gaps with the same
visible set.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine import registry
from mocapfill_gui.engine.api import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    GapFill,
    MethodRunner,
    Partial,
    PoseBlock,
    Progress,
    Unfillable,
    no_partial,
)
from mocapfill_gui.engine.auto import average, evidence, members, schedule
from mocapfill_gui.engine.auto.classic_jobs import CheapJob, CheapResult, CheapRunner, Hider, real_fills, run_method
from mocapfill_gui.engine.auto.meter import Meter
from mocapfill_gui.engine.auto.schedule import batches
from mocapfill_gui.engine.auto.scores import annotate, combined, marker_scores, own_estimate, rmse_by_marker
from mocapfill_gui.engine.fill_meta import (
    CANNOT_FILL_WORDS,
    FAILED_WORDS,
    ONLY_METHOD_WORDS,
    BlendMember,
    MethodRef,
    Skip,
    SkipReason,
)
from mocapfill_gui.engine.grouping import MIN_TEST_FRAMES, TEST_ROUNDS, Group, group_gaps, place_tests

__all__ = ["MIN_TEST_FRAMES", "TEST_ROUNDS", "Candidate", "Group", "group_gaps", "place_tests", "run_auto"]

log = logging.getLogger(__name__)
HINT_MIN_S = 2.0  # a lone marker's gap this long is tested with its real donors too (see _hinted)
# rough costs (seconds) that share the progress bar out between stages
CHEAP_FILL_S = 0.004
COSTLY_RUN_S = 0.15
COSTLY_GROUP_S = 0.03
COSTLY_SAMPLE_S = 1.2e-6  # the prior's database and root frames for the take: 5 s at 100k frames x 41 markers
# what the test rounds' shared parts (the prior with that round's own frames) may hold at once;
# beyond it the least recently used is dropped and rebuilt when needed (same result, more time):
# on a 120k-frame take one round's own frames are 180 MB and four would not fit in 2 GB
SHARED_BYTES = 256 * 2**20
ROUND_BYTES_PER_SAMPLE = 2 * 3 * 4 + 1  # a round's own-frames chunk: float32 pose and velocity, presence


@dataclass(frozen=True)
class Candidate:
    """A method auto can choose. ``costly`` ones are tested only where they can win;
    ``share(ctx, options)`` resolves once what many runs on variants of ``ctx`` can share."""

    run: MethodRunner
    costly: bool = False
    share: Callable[[FillContext, FillOptions], FillOptions] | None = None
    extrapolates: bool = False  # may fill a gap seen on one side only (the take's start or end)


class _Auto:
    def __init__(self, ctx, gaps, options, progress, cancel, partial, candidates: Mapping[str, Candidate]):
        # the prior's own hold-out test (prior/holdout.py) would repeat what auto's test rounds measure;
        # its rigid candidate is the one best donor set: with the average over three, auto itself
        # chose worse (one marker 2 s 18.5 -> 19.9 mm, 36 cases) though rigid alone did better
        options = replace(
            options,
            prior_tuning=replace(options.prior_tuning, holdout=False),
            classic=replace(options.classic, rigid_sets=1),
        )
        self.ctx, self.options, self.cancel, self.partial = ctx, options, cancel, partial
        self.pose_later = options.pose_later  # the caller poses the fills it shows
        self.blocks: dict[str, PoseBlock] = {}  # pose blocks made, by key: once per solve, however often chosen
        self.names = tuple(options.auto.candidates)
        self.cands = candidates
        self.cheap = [c for c, m in enumerate(self.names) if not candidates[m].costly]
        self.costly = [c for c, m in enumerate(self.names) if candidates[m].costly]
        self.groups = group_gaps(gaps)
        self.group_of = {g: gr for gr in self.groups for g in gr.gaps}
        self.rounds = TEST_ROUNDS[: options.auto.rounds]
        visible = ~np.isnan(ctx.positions).any(axis=2)
        self.placed = [place_tests(self.groups, visible, side, far) for side, far in self.rounds]
        n_g, n_c, n_r = len(self.groups), len(self.names), len(self.rounds)
        self.errors = np.full((n_g, n_c, n_r), np.inf)
        self.by_marker: dict[tuple[int, int, int], dict[int, float]] = {}
        self.test_values: dict[int, dict[tuple[int, int], dict[Gap, np.ndarray]]] = {}  # group -> (c, s) -> fills
        self.averaged: dict[int, tuple[tuple, list[FillOutcome]]] = {}  # group -> (what it blends, outcomes)
        self.frames = np.zeros((n_g, n_r), dtype=int)
        for s, placed in enumerate(self.placed):
            for i, tests in placed.items():
                self.frames[i, s] = max(t.frames for t in tests)
        self.real: list[dict[Gap, FillOutcome]] = [{} for _ in self.names]
        self.own = np.full((n_g, n_c), np.nan)
        self.skipped: dict[tuple[int, int], Skip] = {}  # (group, costly method) -> why it was not tested
        self.hider = Hider(ctx)
        cheap_runs = {m: candidates[m].run for m in self.names if not candidates[m].costly}
        self.cheap_runner = CheapRunner(ctx, options, cheap_runs, self.hider)
        self.shared: OrderedDict[tuple[int, int], FillOptions | MocapfillError] = OrderedDict()
        self.one_sided = one_sided(ctx, gaps)
        self.shown: dict[Gap, FillOutcome] = {}  # what partial() was last handed per gap
        n_gaps = len(gaps)
        cheap_cost = n_gaps * (n_r + 1) * len(self.cheap) * CHEAP_FILL_S
        costly_cost = len(self.costly) * (self._costly_real_cost() + n_r * (COSTLY_RUN_S * 3 + COSTLY_GROUP_S * n_g))
        self.meter = Meter(progress, cheap_cost + costly_cost)

    # -- running one method on some gaps -------------------------------------------------
    def _run(self, c: int, ctx: FillContext, gaps: list[Gap], options: FillOptions, say: Progress):
        return run_method(self.cands[self.names[c]].run, self.names[c], ctx, gaps, options, say, self.cancel)

    def _run_real(self, c: int, gaps: list[Gap], say: Progress) -> dict[Gap, FillOutcome]:
        m = self.names[c]
        run, ext = self.cands[m].run, self.cands[m].extrapolates
        return real_fills(run, m, self.ctx, gaps, self.options, self.one_sided, ext, say, self.cancel)

    def _test(self, c: int, s: int, batch: list[int], options: FillOptions, say: Progress) -> None:
        tests = {i: self.placed[s][i] for i in batch if i in self.placed[s]}
        flat = [t for ts in tests.values() for t in ts]
        if not flat:
            return
        if self.cancel():
            raise Cancelled()
        with self.hider.hidden(flat) as test_ctx:
            out = self._run(c, test_ctx, flat, options, say)
        self._record(c, s, tests, out)

    def _record(self, c: int, s: int, tests: Mapping[int, list[Gap]], out: Mapping[Gap, FillOutcome]) -> None:
        """Round ``s``'s test outcomes of method ``c``, kept for the choice, the blend and the evidence."""
        for i, ts in tests.items():
            self.test_values.setdefault(i, {})[c, s] = {t: o.values for t in ts if isinstance(o := out.get(t), GapFill)}
            per = rmse_by_marker(out, ts, self.ctx.positions)
            self.by_marker[i, c, s] = per
            if len(per) == len(ts) and all(np.isfinite(v) for v in per.values()):
                sq = sum(per[t.marker] ** 2 * t.frames for t in ts)
                self.errors[i, c, s] = float(np.sqrt(sq / sum(t.frames for t in ts)))

    def _hint_for(self, g: Gap) -> bool:
        """Measured on benchmarks/accuracy.py: with the real gaps' donors, tests of body parts and
        of long gaps tell better what the real fill will do (auto on both arms 2 s 192.8 -> 167.1
        mm, left leg 1 s 178.4 -> 156.6, one marker 4 s 17.5 -> 15.3); a lone marker's short gap
        is better tested with donors chosen near the test (0.25 / 1 s: 3.8 / 12.8 mm with the
        search, 3.9 / 13.1 with the real donors)."""
        return len(self.group_of[g].gaps) > 1 or g.frames >= HINT_MIN_S * self.ctx.rate

    def _test_options(self, c: int, s: int) -> FillOptions | None:
        """Options for method ``c`` in round ``s``, its shared part resolved once per round."""
        share = self.cands[self.names[c]].share
        opts = replace(self.options, values_only=True)
        if share is None:
            return opts
        if (c, s) not in self.shared:
            every = [t for ts in self.placed[s].values() for t in ts]
            with self.hider.hidden(every) as round_ctx:
                try:
                    self.shared[c, s] = share(round_ctx, opts)
                except MocapfillError as e:
                    self.shared[c, s] = e
        self.shared.move_to_end((c, s))
        while len(self.shared) > 1 and sum(map(_own_bytes, self.shared.values())) > SHARED_BYTES:
            self.shared.popitem(last=False)
        got = self.shared[c, s]
        return None if isinstance(got, MocapfillError) else got

    # -- the stages -----------------------------------------------------------------------
    def cheap_jobs(self, k: int, batch: list[int], part: str = "whole") -> list[CheapJob]:
        """Batch ``k``'s classic work, one job per method (``classic_jobs``; ``part`` "real" for the
        first of a split job)."""
        gaps = tuple(g for i in batch for g in self.groups[i].gaps)
        tests = tuple(tuple((i, tuple(placed[i])) for i in batch if i in placed) for placed in self.placed)
        one_sided = tuple((g, self.one_sided[g]) for g in gaps if g in self.one_sided)
        hinted = frozenset(g for g in gaps if self._hint_for(g))
        words = self._groups_words(batch)
        ext = {c: self.cands[self.names[c]].extrapolates for c in self.cheap}
        return [CheapJob(k, c, self.names[c], gaps, tests, one_sided, hinted, ext[c], words, part) for c in self.cheap]

    def run_cheap(self, job: CheapJob) -> CheapResult:
        say = self.meter.stage(job.cost * CHEAP_FILL_S, "")
        res = self.cheap_runner.run(job, say, self.cancel)
        say.end()
        return res

    def count_elsewhere(self, job: CheapJob, words: str) -> None:
        """A job the helper process ran: its share of the progress bar, done."""
        self.meter.stage(job.cost * CHEAP_FILL_S, "")(1.0, words)

    def merge_cheap(self, res: CheapResult) -> None:
        c = res.job.c
        self.real[c].update(res.real)
        for s, out in res.tests.items():
            self._record(c, s, {i: list(ts) for i, ts in res.job.tests[s]}, out)

    def cheap_done(self, batch: list[int]) -> None:
        """Batch's classic results all in: their estimates, and each group's best handed over."""
        for i in batch:
            self.own[i, self.cheap] = [own_estimate(self.real[c], self.groups[i].gaps) for c in self.cheap]
        log.debug("auto: %s tested for %s", ", ".join(self.names[c] for c in self.cheap), self._groups_words(batch))
        self._hand_over(batch, settled=not self.costly)

    def helper_methods(self) -> tuple[str, ...] | None:
        """The classic candidates by name, if they are the registry's own (the helper process
        looks them up there); None for candidates it could not run."""
        names = tuple(self.names[c] for c in self.cheap)
        own = all(m in registry.METHODS and registry.METHODS[m].run is self.cands[m].run for m in names)
        return names if own else None

    def shrink_costly(self, n_groups: int) -> None:
        self.meter.shrink(n_groups * len(self.rounds) * (COSTLY_RUN_S + COSTLY_GROUP_S))

    def cheap_stage(self, k: int, batch: list[int]) -> None:
        for job in self.cheap_jobs(k, batch):
            self.merge_cheap(self.run_cheap(job))
        self.cheap_done(batch)

    def costly_real(self, c: int) -> None:
        self.apply_costly_real(c, self.run_costly_real(c), range(len(self.groups)))

    def _costly_real_cost(self) -> float:
        return COSTLY_RUN_S * 3 + COSTLY_GROUP_S * len(self.groups) + COSTLY_SAMPLE_S * self.ctx.positions[..., 0].size

    def run_costly_real(self, c: int) -> dict[Gap, FillOutcome]:
        gaps = [g for gr in self.groups for g in gr.gaps]
        say = self.meter.stage(self._costly_real_cost(), f"filling every gap with {self.names[c]}: ")
        out = self._run_real(c, gaps, say)
        say.end()
        return out

    def apply_costly_real(self, c: int, out: Mapping[Gap, FillOutcome], groups: Iterable[int]) -> None:
        for i in groups:
            gr = self.groups[i]
            self.real[c].update((g, out[g]) for g in gr.gaps)
            self.own[i, c] = own_estimate(self.real[c], gr.gaps)

    def screen(self, c: int, groups: Iterable[int] | None = None) -> list[int]:
        """Of ``groups`` (all), those where method ``c`` could still win; the others are settled now."""
        floor = float(self.options.auto.prior_floor)
        keep, settled = [], []
        for i in range(len(self.groups)) if groups is None else groups:
            own_c = self.own[i, c]
            cheap_scores = combined(self.errors[i][self.cheap], self.own[i][self.cheap])
            best = float(np.min(cheap_scores)) if len(cheap_scores) else np.inf
            if np.isinf(own_c):
                self.skipped[i, c] = self._cannot_fill(i, c)
                settled.append(i)
                continue
            if not np.isfinite(best):  # nothing cheap can fill it: the costly method wins untested
                self.skipped[i, c] = Skip(self.names[c], SkipReason.ONLY_METHOD, ONLY_METHOD_WORDS)
                settled.append(i)
                continue
            n_tests = int(np.isfinite(self.errors[i][self.cheap]).any(axis=0).sum())
            bound = own_c * (n_tests * floor + 1) / (n_tests + 1) if np.isfinite(own_c) else 0.0
            # where the group may be blended, a method that cannot win alone can still join the
            # blend (within average.WITHIN x the best): it is tested unless it cannot even do that
            reach = average.WITHIN if self._blendable(i) else 1.0
            if bound >= reach * best:
                alone = ", alone or blended" if reach > 1 else ""
                words = f"not tested: its own estimate {own_c:.1f} leaves it no chance against {best:.1f}{alone}"
                self.skipped[i, c] = Skip(self.names[c], SkipReason.NO_CHANCE, words)
                settled.append(i)
            else:
                keep.append(i)
        if settled:
            self._hand_over(settled, settled=True)
        return keep

    @property
    def rounds_fit(self) -> bool:
        """Whether every test round's shared part (the prior with that round's own frames: pose,
        velocity and presence of every marker-frame) fits ``SHARED_BYTES`` at once."""
        per_round = self.ctx.n_frames * self.ctx.n_markers * ROUND_BYTES_PER_SAMPLE
        return len(self.rounds) * per_round <= SHARED_BYTES

    def _cannot_fill(self, i: int, c: int) -> Skip:
        """Why method ``c`` has no fill for group ``i``: its failure in its own words, if it failed."""
        m = self.names[c]
        why = next((o.reason for g in self.groups[i].gaps if isinstance(o := self.real[c].get(g), Unfillable)), "")
        if why.startswith(f"{m} {FAILED_WORDS}: "):
            return Skip(m, SkipReason.FAILED, why[len(m) + 1 :])
        return Skip(m, SkipReason.CANNOT_FILL, CANNOT_FILL_WORDS)

    def costly_tests(self, c: int, todo: list[int]) -> None:
        """Batch by batch, each handed over once its rounds are in; where the rounds' shared parts
        do not fit at once (a long take), round by round instead, each part made once: batch by
        batch they were rebuilt for every batch and round (121k frames: 1.96x the time per frame
        of 11k). The same test runs either way, so the same fills; only the hand-over comes later."""
        groups = [[todo[j] for j in batch] for batch in batches(len(todo))]
        if self.rounds_fit:
            for batch in groups:
                self.costly_test_batch(c, batch)
            return
        for s in range(len(self.rounds)):
            for batch in groups:
                self._costly_round(c, s, batch)
            self.shared.pop((c, s), None)  # never needed again
        for batch in groups:
            self._hand_over(batch, settled=True)

    def costly_test_batch(self, c: int, groups: list[int]) -> None:
        for s in range(len(self.rounds)):
            self._costly_round(c, s, groups)
        self._hand_over(groups, settled=True)

    def _costly_round(self, c: int, s: int, groups: list[int]) -> None:
        words = self._groups_words(groups)
        cost = COSTLY_RUN_S + COSTLY_GROUP_S * len(groups)
        say = self.meter.stage(cost, f"testing {self.names[c]} near {words}, round {s + 1} of {len(self.rounds)}: ")
        opts = self._test_options(c, s)
        if opts is not None:
            self._test(c, s, groups, opts, say)
        say.end()

    # -- choosing and handing over ------------------------------------------------------
    def _blendable(self, i: int) -> bool:
        return self.options.auto.average and len(self.groups[i].gaps) <= average.MAX_GAPS

    def choose(self, i: int) -> list[FillOutcome]:
        """Group ``i``'s outcomes as they stand, with the neighbour poses of the fills kept, unless
        the caller asked for them later too (posing a long unit takes a while: Cancel is heard
        between groups)."""
        if self.cancel():
            raise Cancelled()
        if self.pose_later:
            return self._choose(i)
        return [_posed(o, self.blocks) for o in self._choose(i)]

    def _choose(self, i: int) -> list[FillOutcome]:
        gr = self.groups[i]
        score = combined(self.errors[i], self.own[i])
        mine = [(c, self.skipped[i, c]) for c in self.costly if (i, c) in self.skipped]  # not a scan of all groups
        forced = [c for c, skip in mine if skip.forced]
        for c in forced:
            score[c] = self.own[i, c] if np.isfinite(self.own[i, c]) else 0.0
        skipped = [skip for _, skip in mine]
        if not np.isfinite(score).any():
            return self._per_member(i, skipped)
        best = int(np.argmin(score))
        if not forced and self._blendable(i):
            mix = average.blend(
                score,
                self.own[i],
                self.test_values.get(i, {}),
                [self.placed[s].get(i) for s in range(len(self.rounds))],
                self.ctx.positions,
            )
            if mix is not None and mix.score < score[best]:
                return self._averaged(i, mix, score, skipped)
        per_marker = marker_scores(self.by_marker, self.real[best], i, best, len(self.rounds), gr.gaps)
        tests = [self.test_values.get(i, {}).get((best, s)) for s in range(len(self.rounds))]
        out: list[FillOutcome] = []
        for g in gr.gaps:
            chosen = self.real[best][g]
            assert isinstance(chosen, GapFill)  # a method that left any gap of the group unfilled scores inf
            o = annotate(
                chosen, self.names, self.errors[i], self.own[i], score, self.frames[i], best, per_marker, skipped
            )
            why = self.skipped.get((i, best))
            out.append(self._with_evidence(o, i, self.names[best], tests, why.words if why is not None else ""))
        return out

    def _per_member(self, i: int, skipped: list[Skip]) -> list[FillOutcome]:
        """No method fills group ``i`` as a whole: each member decided on its own marker's
        evidence (``members``); a member no method filled keeps every method's reason."""
        gr = self.groups[i]
        out: list[FillOutcome] = []
        for g in gr.gaps:
            ms = members.member_scores(g, i, self.real, self.by_marker, self.placed)
            if ms.chosen is None:
                out.append(Unfillable(g, "auto", members.unfilled_reason(g, self.names, self.real)))
                continue
            c = ms.chosen
            chosen = self.real[c][g]
            assert isinstance(chosen, GapFill)  # member_scores chooses only among the methods that filled it
            mine = [members.for_member(s, g, self.real[self.names.index(s.method)]) for s in skipped]
            per = marker_scores(self.by_marker, self.real[c], i, c, len(self.rounds), [g])
            o = annotate(chosen, self.names, ms.tests, ms.own, ms.score, ms.frames, c, per, mine)
            o = replace(o, quality_basis=members.basis_words(ms, len(gr.gaps), self.names) + o.quality_basis)
            tests = [self.test_values.get(i, {}).get((c, s)) for s in range(len(self.rounds))]
            why = next((s.words for s in mine if s.method == self.names[c]), "")
            out.append(self._with_evidence(o, i, self.names[c], tests, why))
        return out

    def _with_evidence(self, o: GapFill, i: int, method: str, fills, why_untested: str = "") -> GapFill:
        """``o`` with the chosen method's fills of its marker's test stretches (``evidence``)."""
        placed = [self.placed[s].get(i) for s in range(len(self.rounds))]
        ev = evidence.evidence(o.gap, method, self.rounds, placed, fills, self.ctx.positions, why_untested)
        return replace(o, evidence=ev)

    def _averaged(self, i: int, mix: average.Blend, score: np.ndarray, skipped: list[Skip]) -> list[FillOutcome]:
        """The group filled by the blend of its candidates (``average``), annotated as auto does."""
        gr = self.groups[i]
        members = [int(c) for c in np.flatnonzero(mix.weights > 0)]
        lead = max(members, key=lambda c: mix.weights[c])
        names = (*self.names, average.METHOD)
        errs = np.vstack([self.errors[i], mix.errors])
        own = np.append(self.own[i], mix.own)
        scores = np.append(score, mix.score)
        key = (
            tuple(np.round(mix.weights, 12)),
            tuple(id(self.real[c].get(g)) for c in members for g in gr.gaps),
            tuple(skipped),  # a method found failed since is said in the fills' reason
        )
        cached = self.averaged.get(i)
        if cached is not None and cached[0] == key:  # the very outcomes handed over already
            return cached[1]
        sums: dict[int, list[float]] = {}
        for c in members:
            for m, v in marker_scores(self.by_marker, self.real[c], i, c, len(self.rounds), gr.gaps).items():
                acc = sums.setdefault(m, [0.0, 0.0])
                acc[0] += float(mix.weights[c]) * v
                acc[1] += float(mix.weights[c])
        per_marker = {m: a / w for m, (a, w) in sums.items() if w > 0}
        weights = mix.members(self.names)
        mixed = f"{average.METHOD} of " + ", ".join(f"{m} {w:.2f}" for m, w in weights.items())
        ref = MethodRef.blend(tuple(BlendMember(m, w) for m, w in weights.items()))
        kept = self.test_values.get(i, {})
        tests = [evidence.blended(mix.weights, members, kept, s) for s in range(len(self.rounds))]
        out: list[FillOutcome] = []
        for g in gr.gaps:
            fills: dict[int, GapFill] = {}
            for c in members:
                f = self.real[c][g]
                assert isinstance(f, GapFill)  # a member's score is finite only if it filled every gap
                fills[c] = f
            values = np.zeros_like(fills[lead].values)
            for c, f in fills.items():
                values += float(mix.weights[c]) * f.values
            base = fills[lead]
            blended = replace(  # the lead member's own record stays
                base,
                values=values,
                ref=ref,
                donors=tuple(dict.fromkeys(d for f in fills.values() for d in f.donors)),
                frame_cost=None,
            )
            out.append(
                self._with_evidence(
                    annotate(blended, names, errs, own, scores, self.frames[i], len(self.names), per_marker, skipped),
                    i,
                    mixed,
                    tests,
                )
            )
        self.averaged[i] = (key, out)
        return out

    def _hand_over(self, groups: list[int], settled: bool) -> None:
        """Each group's current best to ``partial``: only what changed, plus what is now final."""
        new: list[FillOutcome] = []
        done: list[Gap] = []
        for i in groups:
            for o in self.choose(i):
                if not settled and isinstance(o, Unfillable):  # a costly method may still fill it: say nothing yet
                    continue
                before = self.shown.get(o.gap)
                if before is None or _differs(before, o):
                    new.append(o)
                    self.shown[o.gap] = o
            if settled:
                done.extend(g for g in self.groups[i].gaps)
        if new or done:
            self.partial(new, done)

    def _groups_words(self, groups: list[int]) -> str:
        n = len(self.groups)
        if len(groups) == 1:
            gr = self.groups[groups[0]]
            what = f"{len(gr.gaps)} gaps" if len(gr.gaps) > 1 else "the gap"
            return f"{what} at frames {self.ctx.frames_text(gr.start, gr.stop)} (group {groups[0] + 1} of {n})"
        return f"groups {groups[0] + 1}-{groups[-1] + 1} of {n}"


def _own_bytes(shared: FillOptions | MocapfillError) -> int:
    """Memory a round's shared options hold of their own: the chunks not in the base database."""
    db = getattr(shared, "prior", None)
    chunks = getattr(db, "chunks", None)
    if not chunks:
        return 0
    base = getattr(db, "base", None)
    known = {id(c) for c in getattr(base, "chunks", ())}
    return sum(
        sum(a.nbytes for a in (c.pose, c.vel, c.acc, c.present) if isinstance(a, np.ndarray) and all(a.strides))
        for c in chunks
        if id(c) not in known
    )


def one_sided(ctx: FillContext, gaps: list[Gap]) -> dict[Gap, str]:
    """Gaps whose marker is never seen before them or never after (the take's start or end
    for that marker), with where they are in words."""
    seen = ~np.isnan(ctx.positions).any(axis=2)
    ever = seen.any(axis=0)
    first = np.where(ever, seen.argmax(axis=0), ctx.n_frames)  # each marker's first and last seen frame
    last = np.where(ever, ctx.n_frames - 1 - seen[::-1].argmax(axis=0), -1)
    out: dict[Gap, str] = {}
    for g in gaps:
        label = ctx.labels[g.marker]
        if first[g.marker] >= g.start:
            out[g] = "gap at the take's start" if g.start == 0 else f"{label} is not seen before this gap"
        elif last[g.marker] < g.stop:
            out[g] = "gap at the take's end" if g.stop == ctx.n_frames else f"{label} is not seen after this gap"
    return out


def _posed(o: FillOutcome, made: dict[str, PoseBlock]) -> FillOutcome:
    """``o`` with its neighbour poses made, if they were left for later (``FillOptions.pose_later``);
    ``made``: the blocks made so far, shared by a solve's fills and by every hand-over of them."""
    if isinstance(o, GapFill) and o.neighbours is not None and o.neighbours.posing is not None:
        return replace(o, neighbours=o.neighbours.posed(made))
    return o


def _differs(a: FillOutcome, b: FillOutcome) -> bool:
    """A new fill, or the same one with new evidence (a method tested since, or failed), or a
    refusal whose reason changed: handed over again, so the technician reads why it was kept."""
    if isinstance(a, GapFill) and isinstance(b, GapFill):
        return a.method != b.method or a.values is not b.values or a.quality != b.quality or a.auto != b.auto
    if isinstance(a, Unfillable) and isinstance(b, Unfillable):
        return a.reason != b.reason
    return type(a) is not type(b)


def run_auto(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress,
    cancel: Cancel,
    partial: Partial | None = None,
    *,
    candidates: Mapping[str, Candidate],
) -> list[FillOutcome]:
    """``candidates``: the methods auto may choose, by name (auto/registered.py passes the registry's)."""
    unknown = [c for c in options.auto.candidates if c not in candidates]
    if unknown:
        raise ValueError(f"auto cannot try {', '.join(unknown)}; it chooses among {', '.join(candidates)}")
    if not gaps:
        return []
    a = _Auto(ctx, gaps, options, progress, cancel, partial or no_partial, candidates)
    schedule.run(a)
    results: dict[Gap, FillOutcome] = {}
    for i in range(len(a.groups)):
        for o in a.choose(i):
            shown = a.shown.get(o.gap)  # the very outcome handed over already, so nobody sees a change
            results[o.gap] = shown if shown is not None and not _differs(shown, o) else o
    return [results[g] for g in gaps]
