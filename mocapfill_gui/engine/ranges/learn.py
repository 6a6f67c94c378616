"""Learning a calibration table from records of fills whose true error is known.

Leave-one-actor-out throughout: the residuals that set each interval come from predictions
made by a model fitted without that record's actor (cross-fitted split-conformal), so the
interval's width holds what changes from one actor to the next, which is what a new take
brings. Which of a few short lists of evidence a cell's centre reads (``CANDIDATES``), and
whether its residuals are scaled by the spread of the fill's own local tests (``FLOORS``), is
chosen the same way: the choice whose leave-one-actor-out intervals are narrowest. The table's
models are then fitted on every actor.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.engine.ranges.collect import Record
from mocapfill_gui.engine.ranges.error_range import COVERAGE
from mocapfill_gui.engine.ranges.model import Cell, Model, Table, line, quantile_pair
from mocapfill_gui.engine.ranges.subjects import Subject, group, lone, member, test_spread, vector

EDGES = (0.5, 1.5, 3.0)  # seconds: the cells' upper bounds (the last cell holds anything longer)
MIN_CELL = 30  # residuals a cell needs; thinner ones merge with their neighbour
MIN_RECORDS = 20  # a method and level with fewer gets no model (its fills get no range)
RIDGE = 1e-2
PARSIMONY = 0.05  # log-width a feature list must save over a shorter one to be chosen (5 % narrower)

# What a cell's centre may read beyond the method's own estimate. Measured leave-one-actor-out on
# the shared and the vendor takes (benchmarks/calibration.py): richer lists (the tests, the gap's
# length, the marker's speed, k) fitted on some actors moved the centre the wrong way for others
# (one marker, pattern and spline: 82-86 % inside the range without them, 71-72 % with them), so
# a cell reads the estimate alone, scaled by its own local tests' spread where that narrows the
# range. The exception is the chord bow for a linear fill: a straight line between the borders
# misses exactly what the path bows off it, and reading it narrowed linear ranges of short gaps
# from 5.5x to 2.7x (upper / lower) at the same share inside.
CANDIDATES: dict[str, tuple[tuple[str, ...], ...]] = {
    "gap": ((),),
    "group": ((),),
    # a member's line moves its group's centre ("group") or its own estimate, as a lone gap's, by
    # how much the marker moves over the take against its group's markers (a hand more than a shoulder)
    "member": (("group",), ("own",), ("group", "share_mobility"), ("own", "share_mobility")),
}
BY_METHOD: dict[tuple[str, str], tuple[tuple[str, ...], ...]] = {
    ("linear", "gap"): ((), ("log_chord",), ("log_estimate", "log_chord")),
    ("linear", "member"): (
        ("group",),
        ("own",),
        ("group", "share_mobility"),
        ("own", "share_mobility"),
        ("own", "log_chord"),
        ("own", "log_estimate", "log_chord"),
    ),
}


@dataclass(frozen=True)
class Example:
    """A subject whose true error is known: what a model is fitted and judged on."""

    subject: Subject
    true: float
    actor: str
    row: str
    key: tuple  # (case, setting, method, group): a member's group example has the same


def examples(records: Iterable[Record | tuple[Record, str]]) -> list[Example]:
    """Lone gaps, groups and members of the records (a record may come with its setting)."""
    by_group: dict[tuple, list[Record]] = {}
    for item in records:
        r, setting = item if isinstance(item, tuple) else (item, "")
        by_group.setdefault((r.case, setting, r.facts.method, r.group), []).append(r)
    out: list[Example] = []
    for key, rs in by_group.items():
        if len(rs) != rs[0].facts.group_size:  # a member left unfilled: the group's figure is not whole
            rs = [r for r in rs if r.facts.group_size == 1]
        if not rs:
            continue
        if rs[0].facts.group_size == 1:
            for r in rs:
                s = lone(r.facts)
                if s is not None:
                    out.append(Example(s, r.true, r.actor, r.row, key))
            continue
        frames = [r.frames for r in rs]
        g = group([r.facts for r in rs], frames)
        if g is None:
            continue
        true = math.sqrt(sum(r.true**2 * n for r, n in zip(rs, frames)) / sum(frames))
        out.append(Example(g, true, rs[0].actor, rs[0].row, key))
        for r in rs:
            m = member(r.facts, g)
            if m is not None:
                out.append(Example(m, r.true, r.actor, r.row, key))
    return out


def _log(v: float) -> float:
    return math.log(max(v, 1e-12))


def _weights(exs: Sequence[Example]) -> np.ndarray:
    """Each row of cases weighs alike in a fit, so hundreds of short scattered gaps do not drown
    the body parts and the single markers."""
    count: dict[str, int] = {}
    for e in exs:
        count[e.row] = count.get(e.row, 0) + 1
    return np.array([1.0 / count[e.row] for e in exs])


def _fit(exs: Sequence[Example], feats: tuple[str, ...], offsets: np.ndarray) -> tuple[float, ...]:
    """Weighted ridge least squares of log(true) - offset on [1, features]."""
    X = np.column_stack([np.ones(len(exs))] + ([np.array([vector(e.subject, feats) for e in exs])] if feats else []))
    y = np.array([_log(e.true) for e in exs]) - offsets
    w = _weights(exs)
    A = X.T @ (X * w[:, None]) + RIDGE * np.diag([0.0] + [1.0] * len(feats))
    return tuple(float(c) for c in np.linalg.solve(A, X.T @ (y * w)))


def _split(candidate: tuple[str, ...]) -> tuple[str, tuple[str, ...]]:
    """A member's candidate names its base first ("group" or "own"); the others' is the estimate."""
    if candidate and candidate[0] in ("group", "own"):
        return ("group" if candidate[0] == "group" else "estimate"), candidate[1:]
    return "estimate", candidate


def _offsets(exs: Sequence[Example], groups: Mapping[tuple, float] | None, base: str = "estimate") -> np.ndarray:
    """What a line moves: the log of each example's estimate, or its group's centre."""
    if base == "group":
        assert groups is not None
        return np.array([groups[e.key] for e in exs])
    return np.array([_log(e.subject.estimate) for e in exs])


def _bins(seconds: Sequence[float]) -> list[float]:
    """The cells' upper bounds: ``EDGES``, a bin with fewer than ``MIN_CELL`` examples merged
    into the next (the last into the one before); the last bound is always inf."""
    tops = [*EDGES, math.inf]
    counts = [0] * len(tops)
    for s in seconds:
        counts[next(i for i, t in enumerate(tops) if s <= t)] += 1
    out: list[float] = []
    carry = 0
    for top, n in zip(tops, counts):
        carry += n
        if carry >= MIN_CELL:
            out.append(top)
            carry = 0
    if not out:
        return [math.inf]
    out[-1] = math.inf
    return out


def _cross(
    exs: Sequence[Example], feats: tuple[str, ...], folds: Mapping[str, Mapping[tuple, float] | None], base: str
):
    """Residuals of every example, each from a line fitted without its actor; ``folds``: actor ->
    the group centres of the fit without that actor (members), else None."""
    res = np.full(len(exs), np.nan)
    actors = np.array([e.actor for e in exs])
    for a, groups in folds.items():
        mine = actors == a
        rest = [e for e, m in zip(exs, mine) if not m]
        if len(rest) <= len(feats) + 1 or not mine.any():
            continue
        coef = _fit(rest, feats, _offsets(rest, groups, base))
        held = [e for e, m in zip(exs, mine) if m]
        probe = Cell(math.inf, 1, feats, coef, 0.0, 0.0, 0.0, base=base)
        res[mine] = [_log(e.true) - line(probe, e.subject, groups.get(e.key) if groups else None) for e in held]
    return res


FLOORS = (None, 0.3, 0.5, 1.0)  # the scales a cell may divide its residuals by (model.Cell.scale)


def _scales(exs: Sequence[Example], floor: float | None) -> tuple[np.ndarray, float]:
    """Each example's scale under ``floor``, and the typical test spread it falls back on."""
    if floor is None:
        return np.ones(len(exs)), 0.0
    spreads = [test_spread(e.subject) for e in exs if len(e.subject.tests) >= 2]
    if not spreads:
        return np.ones(len(exs)), 0.0
    typical = float(np.median(spreads))
    probe = Cell(math.inf, 1, (), (0.0,), 0.0, 0.0, 0.0, floor, typical)
    return np.array([probe.scale(e.subject) for e in exs]), typical


def _judged_width(res: np.ndarray, scale: np.ndarray, actors: np.ndarray, coverage: float) -> float:
    """Median log-width of the intervals each actor would get from the others' scores."""
    ok = np.isfinite(res)
    z = res / scale
    widths = []
    for a in set(actors[ok]):
        train = ok & (actors != a)
        held = ok & (actors == a)
        if train.sum() < 2:
            return math.inf
        lo, _, hi = quantile_pair(z[train], coverage)
        widths.append((hi - lo) * scale[held])
    return float(np.median(np.concatenate(widths))) if widths else math.inf


def _learn_cell(
    exs: Sequence[Example], top: float, level: str, folds, final: Mapping[tuple, float] | None, coverage: float
) -> Cell | None:
    """One cell: the candidate features and scale whose leave-one-actor-out intervals are
    narrowest, the line fitted on every actor, and the quantiles of the scores."""
    actors = np.array([e.actor for e in exs])
    scales = {f: _scales(exs, f) for f in FLOORS}
    best = None
    method = exs[0].subject.method if exs else ""
    for candidate in sorted(BY_METHOD.get((method, level), CANDIDATES[level]), key=len):
        base, feats = _split(candidate)
        res = _cross(exs, feats, folds, base)
        if np.isfinite(res).sum() < MIN_CELL // 2:
            continue
        for floor in FLOORS:
            w = _judged_width(res, scales[floor][0], actors, coverage)
            # a longer list or a scale must earn its place: narrower by PARSIMONY (in log)
            simpler = best is not None and (len(feats) > len(best[1]) or (floor is not None and best[2] is None))
            if best is None or w < best[0] - (PARSIMONY if simpler else 1e-9):
                best = (w, feats, floor, res, base)
    if best is None:
        return None
    _, feats, floor, res, base = best
    coef = _fit(exs, feats, _offsets(exs, final, base))
    scale, typical = scales[floor]
    ok = np.isfinite(res)
    z = res[ok] / scale[ok]
    return Cell(top, int(z.size), feats, coef, *quantile_pair(z, coverage), floor, typical, base)


def learn_table(
    records: Iterable[Record | tuple[Record, str]], coverage: float = COVERAGE, about: Mapping | None = None
) -> Table:
    """A table from ``records`` (every method in them, every level), leave-one-actor-out."""
    exs = examples(records)
    actors = sorted({e.actor for e in exs})
    models: dict[tuple[str, str], Model] = {}
    group_centres: dict[str, dict[tuple, float]] = {a: {} for a in actors}  # fold -> key -> group centre (log)
    final_groups: dict[tuple, float] = {}
    for level in ("gap", "group", "member"):
        for method in sorted({e.subject.method for e in exs}):
            mine = [e for e in exs if e.subject.level == level and e.subject.method == method]
            if level == "member":
                mine = [e for e in mine if e.key in final_groups and all(e.key in group_centres[a] for a in actors)]
            if len(mine) < MIN_RECORDS or len(actors) < 2:
                continue
            folds = {a: (group_centres[a] if level == "member" else None) for a in actors}
            final = final_groups if level == "member" else None
            cells = []
            lo = 0.0
            for top in _bins([e.subject.seconds for e in mine]):
                here = [e for e in mine if lo < e.subject.seconds <= top or (lo == 0.0 and e.subject.seconds <= top)]
                lo = top
                cell = _learn_cell(here, top, level, folds, final, coverage)
                if cell is not None:
                    cells.append(cell)
            if not cells:
                continue
            cells[-1] = replace(cells[-1], max_seconds=math.inf)
            model = Model(method, level, tuple(cells))
            models[method, level] = model
            if level == "group":
                _group_centres(mine, model, actors, group_centres, final_groups)
    info = {"actors": actors, "examples": len(exs), **(about or {})}
    return Table(models, coverage, info)


def _group_centres(groups: Sequence[Example], model: Model, actors, per_fold: dict, final: dict) -> None:
    """Each group's centre (log) from the table's model, and from a model fitted without each
    actor in turn: what the members' lines start from, in the fit and in its cross-check."""
    for e in groups:
        c = model.cell(e.subject.seconds)
        final[e.key] = model.centre_log(e.subject) + c.scale(e.subject) * c.mid
    for a in actors:
        rest = [e for e in groups if e.actor != a]
        for cell in model.cells:
            mine = [e for e in rest if model.cell(e.subject.seconds) is cell]
            if len(mine) <= len(cell.features) + 1:
                continue
            probe = replace(cell, coef=_fit(mine, cell.features, _offsets(mine, None, cell.base)))
            for e in groups:
                if model.cell(e.subject.seconds) is cell:
                    per_fold[a][e.key] = line(probe, e.subject) + cell.scale(e.subject) * cell.mid
