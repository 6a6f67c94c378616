"""The data-driven prior fill: neighbours from the database, then an exact quadratic solve.

Gaps are grouped into solve units (frames with requested missing markers, connected in
time). The largest units get a neighbour index on exactly the markers visible throughout
them, and each body part in them (parts.py) may be searched on its own neighbours too, as a
test on the take's own frames finds best; the rest share one all-marker index (see
estimate.py). The kernel-regression mean of the k aligned neighbours is the pose target and
their velocity the motion target; the actor offset (another body's marker placement) is
measured in the frames around each gap and blended across it (runs.py); then E_pose +
E_motion + E_smooth is minimised exactly per marker run with the real samples at both borders
fixed, and refined under E_skeleton (the distances the take shows between each filled marker
and its segment partners, distances.py) for all runs of a unit together (synthesis.solve_unit).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import (
    Cancel,
    Cancelled,
    FillContext,
    FillOptions,
    FillOutcome,
    GapFill,
    NeighbourTrace,
    Partial,
    Progress,
    Unfillable,
    scaled,
)
from mocapfill_gui.engine.fill_meta import PriorParams, PriorPart, Search
from mocapfill_gui.engine.prior import columns, distances, holdout, parts, quality
from mocapfill_gui.engine.prior import neighbours as nb
from mocapfill_gui.engine.prior import trace as tracing
from mocapfill_gui.engine.prior.database import UNIT_SCALE, PriorDatabase, PriorError, body_scale
from mocapfill_gui.engine.prior.estimate import (
    Estimate,
    Prepared,
    SharedSearch,
    anchor_markers,
    pca_dims,
    regress,
    search,
    tau,
    unit_query_frames,
)
from mocapfill_gui.engine.prior.normalise import RootError, normalise, take_root
from mocapfill_gui.engine.prior.parts import PartSearch
from mocapfill_gui.engine.prior.resolve import resolve_prior
from mocapfill_gui.engine.prior.runs import gap_run
from mocapfill_gui.engine.prior.synthesis import BORDER, solve_unit

METHOD = tracing.METHOD
MIN_UNIT_FEATURES = 6  # fewer markers visible throughout a unit: use the shared search
MIN_FEATURES = 3  # ... unless the prior has too few complete poses for it: then down to this many
NO_POSES = "no prior pose has this marker together with at least three of the markers seen through the gap"
MAX_SPECIFIC_UNITS = 8
# units whose body parts may also get their own search (parts.py), the largest: on a 60 s take with
# scattered gaps every one of the 8 units' parts tested and searched made auto 1.65x main's time
MAX_PART_UNITS = 2
# a unit's own index is searched on at most this many visible markers: every marker of the marker
# sets in use (41-55), while on a 300-marker take the index's PCA (its cost the cube of the features)
# and every distance grew with the whole take's markers, for markers on other bodies
MAX_FEATURES = 64

__all__ = ["PriorError", "resolve_prior", "run_prior", "solve_units"]


class _NoQueryFrames(Exception):
    """A unit's own index has no frame to query (its markers are never all seen with velocity)."""


@dataclass
class Unit:
    start: int
    stop: int
    gaps: list[Gap]


def solve_units(gaps: list[Gap]) -> list[Unit]:
    """Gaps whose frames touch or overlap, merged into runs of frames solved together."""
    units: list[Unit] = []
    for g in sorted(gaps, key=lambda g: (g.start, g.stop, g.marker)):
        if units and g.start <= units[-1].stop:
            units[-1].stop = max(units[-1].stop, g.stop)
            units[-1].gaps.append(g)
        else:
            units.append(Unit(g.start, g.stop, [g]))
    return units


def prepare(ctx: FillContext, db: PriorDatabase, gaps: list[Gap], options: FillOptions) -> Prepared:
    """The take in database columns and root-local mm, with every requested gap hidden."""
    scale = ctx.to_mm / UNIT_SCALE.get(db.units, 1.0)
    take_col = np.array([ctx.labels.index(lab) if lab in ctx.labels else -1 for lab in db.labels])
    world = np.full((ctx.n_frames, len(db.labels), 3), np.nan)
    have = take_col >= 0
    world[:, have] = ctx.positions[:, take_col[have]] * scale
    col_of = {int(t): j for j, t in enumerate(take_col) if t >= 0}
    for g in gaps:
        if g.marker in col_of:
            world[g.start : g.stop, col_of[g.marker]] = np.nan
    _, root = take_root(world, db.labels, db.cluster)
    local = normalise(world, root)
    del world  # a long take's copies add up: one less alive while the velocity is made
    vel = np.gradient(local, 1.0 / ctx.rate, axis=0) if ctx.n_frames >= 3 else np.full_like(local, np.nan)
    body = body_scale(local, [db.labels.index(c) for c in db.cluster])
    return Prepared(db, scale, take_col, root, local, vel, float(ctx.rate), body)


class _Runner:
    def __init__(self, ctx: FillContext, p: Prepared, options: FillOptions, cancel: Cancel):
        self.ctx, self.p, self.options, self.cancel = ctx, p, options, cancel
        self.say: Progress = lambda fraction, message: None  # progress within the current unit
        self.col_of = {int(t): j for j, t in enumerate(p.take_col) if t >= 0}
        self._shared: SharedSearch | None = None
        self._partners: dict[int, list[tuple[int, float, float]]] = {}
        self._shared_usable: bool | None = None
        self.parts_here = True  # whether this unit's parts may get their own search (``run_prior``)
        self.params = PriorParams(options.k, options.w_pose, options.w_motion, options.w_smooth, options.w_skeleton,
                                  options.self_prior, p.db.name, p.db.n_frames)  # fmt: skip

    def shared(self) -> SharedSearch:
        if self._shared is None:
            say = self.say
            self._shared = SharedSearch(
                self.p, self.options, self.cancel, lambda f: say(0.3 * f, "building the all-marker neighbour index")
            )
        return self._shared

    def distances(self, cols: list[int]) -> distances.DistanceModel:
        """Partners of ``cols`` learned from the take's visible frames (once per column and run)."""
        todo = [c for c in cols if c not in self._partners]
        if todo:
            self._partners.update(distances.learn(self.p.local, todo).partners)
        return distances.DistanceModel({c: self._partners[c] for c in cols})

    def solve(self, jobs: list[tuple[Gap, Estimate, int]]) -> dict[Gap, tuple[np.ndarray, np.ndarray]]:
        """Positions and target offsets of the gaps of one unit, solved together.

        ``jobs`` are (gap, its estimate, its column's index in the estimate); the skeleton term
        couples gaps whose markers are each other's partners.
        """
        p, o = self.p, self.options
        runs, offs = [], []
        for g, est, s in jobs:
            run, off = gap_run(p, est, self.col_of[g.marker], s, g, o)
            runs.append(run)
            offs.append(off)
        pairs = None
        if o.w_skeleton > 0:
            info = []
            for g, est, s in jobs:
                lo = int(est.frames[0])
                info.append((g, self.col_of[g.marker], est.spread[g.start - lo : g.stop - lo, s]))
            model = self.distances(sorted({c for _, c, _ in info}))
            # the pose term weighs w_pose per mm^2, whatever the neighbours' spread
            pairs = distances.unit_pairs(model, p.local, info, o.w_skeleton * o.w_pose)
        xs = solve_unit(runs, o.w_motion, o.w_smooth, pairs, self.cancel)
        return {g: (x, off) for (g, _, _), x, off in zip(jobs, xs, offs)}

    def window(self, a: int, b: int) -> tuple[int, int]:
        span = max(int(self.options.prior_tuning.offset_frames), BORDER)
        return max(0, a - span), min(self.ctx.n_frames, b + span)

    def unit(self, unit: Unit, specific: bool) -> list[FillOutcome]:
        out: list[FillOutcome] = []
        todo = []
        for g in unit.gaps:
            if g.marker in self.col_of:
                todo.append(g)
            else:
                label = self.ctx.labels[g.marker] if g.marker < len(self.ctx.labels) else str(g.marker)
                out.append(Unfillable(g, METHOD, f"marker {label} is not in the prior database {self.p.db.name}"))
        if not todo:
            return out
        group = f"prior-{unit.start}-{unit.stop}"
        targets = sorted({self.col_of[g.marker] for g in todo})
        feats = self.features(unit.start, unit.stop, targets)
        shared = self.shared_usable()
        try:
            if (len(feats) >= MIN_UNIT_FEATURES and specific) or (len(feats) >= MIN_FEATURES and not shared):
                try:
                    return out + self.unit_specific(unit, todo, targets, feats, group)
                except _NoQueryFrames:  # no frame nearby shows all those markers: search them one by one
                    pass
            return out + (self.shared_unit(todo, group) if shared else self.own_unit(todo, group))
        except nb.NoNeighbours as e:
            return out + [Unfillable(g, METHOD, f"{e} (database {self.p.db.name})") for g in todo]

    def features(self, a: int, b: int, targets: list[int]) -> list[int]:
        """Search features for frames a..b: the markers visible throughout that the prior has
        together with the targets often enough (``columns.choose_features``), at most
        ``MAX_FEATURES`` of them, those most rigidly tied to the targets."""
        vis = np.isfinite(self.p.local[a:b]).all(axis=2).all(axis=0)
        cands = [int(j) for j in np.flatnonzero(vis) if j not in targets]
        ordered = anchor_markers(self.p.db, cands, targets, len(cands))[:MAX_FEATURES]
        return columns.choose_features(self.p.db, ordered, targets)

    def shared_usable(self) -> bool:
        """Whether enough prior poses have every marker, as the shared all-marker search needs."""
        if self._shared_usable is None:
            self._shared_usable = columns.count_rows(self.p.db, self.p.seen_cols()) >= columns.MIN_ROWS
        return self._shared_usable

    def unit_specific(
        self, unit: Unit, todo: list[Gap], targets: list[int], feats: list[int], group: str
    ) -> list[FillOutcome]:
        p, o, say = self.p, self.options, self.say
        searches = self.part_searches(unit, targets, feats)
        whole = self.estimate(unit.start, unit.stop, targets, feats)
        ests: dict[int, tuple[Estimate, int]] = {}  # column -> its part's estimate, its index there
        for i, (part, how) in enumerate(searches):
            est = parts.columns_of(whole, [targets.index(c) for c in part])
            if not how.whole:
                self.say = scaled(say, i / len(searches), (i + 1) / len(searches), "body part: ")
                try:
                    mine = self.estimate(unit.start, unit.stop, part, list(how.features), how.frame)
                finally:
                    self.say = say
                est = parts.blend(mine, est, how)
            ests.update((c, (est, j)) for j, c in enumerate(part))
        say(0.85, f"solving {len(todo)} marker(s) under pose, motion, smoothness and skeleton")
        solved = self.solve([(g, *ests[self.col_of[g.marker]]) for g in todo])
        # one trace (and pose block) per set of neighbours named: parts on the whole-pose search share it
        named = {c: id(est.rows) for c, (est, _) in ests.items()}
        traces: dict[int, NeighbourTrace] = {}
        if not o.values_only:
            say(0.95, "posing the neighbours for display" if o.neighbour_poses else "noting the neighbours")
            for key in dict.fromkeys(named.values()):
                cols = [c for c in targets if named[c] == key]
                offs_by_col: dict[int, np.ndarray] = {}
                for g in todo:
                    if self.col_of[g.marker] in cols:
                        full = offs_by_col.setdefault(self.col_of[g.marker], np.zeros((unit.stop - unit.start, 3)))
                        full[g.start - unit.start : g.stop - unit.start] = solved[g][1]
                traces[key] = tracing.neighbour_trace(
                    p, ests[cols[0]][0], unit.start, unit.stop, offs_by_col, self.ctx, o.neighbour_poses, o.pose_later
                )
        how_of = {c: how for part, how in searches for c in part}
        out: list[FillOutcome] = []
        for g in todo:
            col = self.col_of[g.marker]
            trace = traces.get(named[col])
            tr = trace.rows(g.start - unit.start, g.stop - unit.start) if trace is not None else None
            est, s = ests[col]
            params = replace(self.params, search=Search.UNIT, part=self.part_record(how_of[col]))
            out.append(tracing.gap_fill(p, g, solved[g][0], est, s, tr, params, group))
        return out

    def part_record(self, how: PartSearch) -> PriorPart | None:
        """What a fill's record says of its part's own search (None where the whole pose's alone)."""
        if how.whole:
            return None
        labels = self.p.db.labels
        return PriorPart(
            tuple(labels[c] for c in how.features),
            tuple(labels[c] for c in how.frame),
            round(how.weight, 3),
            round(how.error, 1),
            round(how.whole_error, 1),
        )

    def part_searches(self, unit: Unit, targets: list[int], feats: list[int]) -> list[tuple[list[int], PartSearch]]:
        """Each part of a unit (``parts``) with how it is searched besides the whole pose: the
        search its test on the take's own frames finds best (or the whole-pose search alone)."""
        alone = PartSearch(tuple(feats), whole=True)
        if not self.options.prior_tuning.parts or not self.parts_here:
            return [(targets, alone)]
        out = []
        n_frame = int(self.options.prior_tuning.anchors)
        self.say(0.0, "finding the body parts among the markers to fill")
        split = parts.split(self.distances(targets), targets)
        for i, part in enumerate(split):
            if len(part) < parts.MIN_MARKERS:  # a lone marker: the whole pose, aligned on its nearest anchors
                out.append((part, alone))
                continue
            if self.cancel():
                raise Cancelled()
            # each part's test takes a tenth of a second or more: the bar is told of each
            self.say(0.0, f"testing how to search body part {i + 1} of {len(split)} ({len(part)} markers)")
            order = anchor_markers(self.p.db, feats, part, len(feats))
            how = parts.choose_search(
                self.p, part, order, unit.stop - unit.start, self.options.k, tau(self.options), n_frame
            )
            if not how.whole:  # the database must have enough poses with those features (``columns``)
                near = columns.choose_features(self.p.db, list(how.features), part)
                usable = len(near) >= MIN_UNIT_FEATURES and set(how.frame) <= set(near)
                how = replace(how, features=tuple(near)) if usable else alone
            out.append((part, how))
        return out

    def estimate(self, a: int, b: int, targets: list[int], feats: list[int], frame: tuple[int, ...] = ()) -> Estimate:
        """Kernel-regression targets for frames a..b (and their window) from an index on ``feats``
        (seen from the pelvis or, with ``frame``, from those anchor markers: ``frames``)."""
        p, o, say = self.p, self.options, self.say
        lo, hi = self.window(a, b)
        say(0.0, f"neighbour index on the {len(feats)} visible markers")
        index = nb.CACHE.get(
            p.db,
            tuple(feats),
            tuple(sorted(set(feats) | set(targets))),
            cancel=self.cancel,
            tau=tau(o),
            dims=pca_dims(p.db, o),
            progress=lambda f: say(0.3 * f, f"building the neighbour index on the {len(feats)} visible markers"),
            frame_cols=frame,
        )
        usable = np.isfinite(p.local[lo:hi][:, feats]).all(axis=(1, 2)) & np.isfinite(p.vel[lo:hi][:, feats]).all(
            axis=(1, 2)
        )
        qf = unit_query_frames(lo, usable)
        if not qf.size:
            raise _NoQueryFrames()
        rows, w = search(
            p,
            index,
            p.local[qf],
            p.vel[qf],
            o,
            self.cancel,
            qf,
            (p.local, p.vel),
            lambda i, n: say(0.3 + 0.55 * i / max(n, 1), f"nearest database poses, frame {i} of {n} queried"),
        )
        anchors = anchor_markers(p.db, feats, targets, int(o.prior_tuning.anchors))
        return regress(p, rows, w, p.local[qf], qf, np.arange(lo, hi), targets, anchors, o)

    def own_unit(self, todo: list[Gap], group: str) -> list[FillOutcome]:
        """Gaps each searched on the markers seen through it that the prior has together with it,
        then solved together: for a prior of partial poses (a take's own frames with no complete
        frame), where the shared all-marker search finds nothing."""
        jobs, out = [], []
        say = self.say
        for i, g in enumerate(todo):
            if self.cancel():
                raise Cancelled()
            self.say = scaled(say, i / len(todo), (i + 1) / len(todo), f"gap {i + 1} of {len(todo)}: ")
            col = self.col_of[g.marker]
            feats = self.features(g.start, g.stop, [col])
            try:
                if len(feats) < MIN_FEATURES:
                    raise nb.NoNeighbours(NO_POSES)
                jobs.append((g, self.estimate(g.start, g.stop, [col], feats), 0))
            except (nb.NoNeighbours, _NoQueryFrames) as e:
                why = str(e) or "no frame near the gap shows the markers it would be searched on"
                out.append(Unfillable(g, METHOD, f"{why} (database {self.p.db.name})"))
            finally:
                self.say = say
        return out + self._fills(jobs, group, Search.OWN)

    def shared_unit(self, todo: list[Gap], group: str) -> list[FillOutcome]:
        """Gaps of a unit, each with its estimate from the shared all-marker search, solved together."""
        p = self.p
        jobs = []
        for g in todo:
            if self.cancel():
                raise Cancelled()
            col = self.col_of[g.marker]
            a, b = self.window(g.start, g.stop)
            vis = np.isfinite(p.local[g.start : g.stop]).all(axis=2).all(axis=0)
            cands = [int(j) for j in np.flatnonzero(vis) if j != col]
            anchors = anchor_markers(p.db, cands, [col], int(self.options.prior_tuning.anchors))
            jobs.append((g, self.shared().estimate(a, b, [col], anchors), 0))
        return self._fills(jobs, group, Search.SHARED)

    def _fills(self, jobs: list[tuple[Gap, Estimate, int]], group: str, search: Search) -> list[FillOutcome]:
        """The gaps of ``jobs`` (each with its own one-marker estimate) solved together."""
        p = self.p
        solved = self.solve(jobs) if jobs else {}
        out: list[FillOutcome] = []
        for g, est, _ in jobs:
            x, offs = solved[g]
            trace = (
                None
                if self.options.values_only
                else tracing.neighbour_trace(
                    p,
                    est,
                    g.start,
                    g.stop,
                    {self.col_of[g.marker]: offs},
                    self.ctx,
                    self.options.neighbour_poses,
                    self.options.pose_later,
                )
            )
            out.append(tracing.gap_fill(p, g, x, est, 0, trace, replace(self.params, search=search), group))
        return out


def _specific_units(units: list[Unit], db_rows: int, options: FillOptions) -> set[int]:
    """Units that get an index of their own: the largest few, within a budget of tree rows.

    Building an index costs time in proportion to its tree (the database, decimated beyond
    ``MAX_TREE_ROWS``), so only the largest units get their own; the many small ones of a
    take with scattered gaps share one all-marker index.
    """
    budget = int(options.prior_tuning.index_budget_rows)
    tree_rows = max(1, min(db_rows, nb.MAX_TREE_ROWS))
    n = int(np.clip(budget // tree_rows, 1, MAX_SPECIFIC_UNITS))
    size = [sum(g.frames for g in u.gaps) for u in units]
    return {int(i) for i in np.argsort(size, kind="stable")[::-1][:n]}


def _unit_words(ctx: FillContext, unit: Unit, i: int, n: int) -> str:
    gaps = len(unit.gaps)
    frames = ctx.frames_text(unit.start, unit.stop)
    return f"frames {frames}, {gaps} gap{'s' if gaps != 1 else ''} (part {i + 1} of {n}): "


def run_prior(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress,
    cancel: Cancel,
    partial: Partial | None = None,
) -> list[FillOutcome]:
    """One outcome per gap: a ``GapFill`` from the prior, or ``Unfillable`` with the reason.

    Raises ``PriorError`` when the prior itself cannot be used (names the file), and
    ``Cancelled`` as soon as ``cancel()`` is true. Each solve unit's fills go to ``partial``
    as soon as they exist, or, when the hold-out test (holdout.py) measures the estimate, once
    it has: a candidate whose estimate changed afterwards would be two steps to undo.
    """
    if not gaps:
        return []
    measure = not options.values_only and options.prior_tuning.holdout  # auto's runs do not
    lone = holdout.lone_gaps(ctx, gaps) if measure else set()  # body parts: handed over as before
    if not lone:
        return _run_prior(ctx, gaps, options, progress, cancel, partial, settle=True)
    fill_share = 1.0 - quality.HOLDOUT_SHARE
    out = _run_prior(ctx, gaps, options, scaled(progress, 0.0, fill_share), cancel, partial, settle=False)
    out = holdout.settle(
        ctx,
        out,
        lone,
        options,
        lambda c, g, o, p, x: _run_prior(c, g, o, p, x, None, settle=True),
        scaled(progress, fill_share, 1.0, "measuring the fill on the same pattern hidden nearby: "),
        cancel,
    )
    if partial is not None:
        partial([o for o in out if isinstance(o, GapFill)], list(gaps))
    return out


def _run_prior(
    ctx: FillContext,
    gaps: list[Gap],
    options: FillOptions,
    progress: Progress,
    cancel: Cancel,
    partial: Partial | None,
    settle: bool,
) -> list[FillOutcome]:
    progress(0.0, "preparing the prior database")
    db = resolve_prior(options.prior, ctx, options, scaled(progress, 0.0, 0.02, "prior database: "), cancel)
    if cancel():
        raise Cancelled()
    progress(0.02, "placing the take in the database's root frame")
    try:
        p = prepare(ctx, db, gaps, options)
    except RootError as e:
        return [Unfillable(g, METHOD, f"cannot place the take's root ({', '.join(db.cluster)}): {e}") for g in gaps]
    runner = _Runner(ctx, p, options, cancel)
    units = solve_units(gaps)
    specific = _specific_units(units, db.n_frames, options)
    frames = [sum(g.frames for g in u.gaps) for u in units]
    # a part's own search costs a test and an index per part: the largest units' parts get it
    parted = set(sorted(specific, key=lambda i: (-frames[i], i))[:MAX_PART_UNITS])
    # the share of the run each step gets: a unit of its own searches and may build an
    # index; units in the shared search mostly reuse the batch queried up front
    weight = [2.0 * f + 100.0 if i in specific else 0.5 * f for i, f in enumerate(frames)]
    shared_windows = [runner.window(g.start, g.stop) for i, u in enumerate(units) if i not in specific for g in u.gaps]
    prefetch = 0.5 * sum(f for i, f in enumerate(frames) if i not in specific) + (100.0 if shared_windows else 0.0)
    total = max(sum(weight) + prefetch, 1e-9)
    lo, span = 0.04, 0.96
    if shared_windows:
        say = scaled(progress, lo, lo + span * prefetch / total, "shared search for the short gaps: ")
        runner.say = say
        runner.shared().prefetch(
            shared_windows, lambda i, n: say(0.3 + 0.7 * i / max(n, 1), f"frame {i} of {n} queried")
        )
    done: dict[Gap, FillOutcome] = {}
    at = prefetch
    for i, unit in enumerate(units):
        if cancel():
            raise Cancelled()
        runner.say = scaled(
            progress,
            lo + span * at / total,
            lo + span * (at + weight[i]) / total,
            _unit_words(ctx, unit, i, len(units)),
        )
        runner.say(0.0, "")
        runner.parts_here = i in parted
        outs = runner.unit(unit, i in specific)
        for o in outs:
            done[o.gap] = o
        if partial is not None:
            if settle:
                partial(outs, [o.gap for o in outs])
            else:  # fills wait for their measured estimate (one step for the review to undo), refusals are final
                refused: list[FillOutcome] = [o for o in outs if not isinstance(o, GapFill)]
                if refused:
                    partial(refused, [o.gap for o in refused])
        at += weight[i]
    return [done[g] for g in gaps]
