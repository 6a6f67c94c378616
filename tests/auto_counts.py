"""How many gaps auto fills against each method alone, on every take in ../shared/data.

Each take is filled as it is (its own gaps) and, where it has enough markers and frames, as a
hard take (``evaluation.cut_hard``: body parts vanishing together from the take's start, until
its end and in the middle, a quarter of the samples missing); 85_02's hard take is also filled
relabelled to names no database knows. No case has a prior database: the prior uses the take's
own frames, as for a marker set nobody has recorded before.

A method alone is counted on the gaps auto may fill with it: auto never continues a gap seen on
one side only (the take's start or end) with a method that does not follow the body
(``registry.EXTRAPOLATING``), so pattern's, spline's and linear's fills of those are left out.

    .venv/bin/python -m tests.auto_counts            # the table, every case (~10 min on 2 free cores)
    .venv/bin/python -m tests.auto_counts 85_02      # the cases whose name contains "85_02"
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
SINGLE = ("prior", "rigid", "pattern", "spline", "linear")
HARD_MIN_MARKERS = 4
HARD_MIN_FRAMES = 100


@dataclass(frozen=True)
class Case:
    name: str
    file: Path
    hard: bool = False
    relabel: bool = False


def cases() -> list[Case]:
    """Every take's own gaps; the hard take of each that has room for one; 85_02 relabelled."""
    files = sorted((DATA / "takes").glob("*.c3d")) + sorted((DATA / "vendors").glob("*.c3d"))
    out = [Case(f"{f.stem} own gaps", f) for f in files]
    out += [Case(f"{f.stem} hard", f, hard=True) for f in files]
    out.append(Case("85_02 hard relabelled", DATA / "takes" / "85_02.c3d", hard=True, relabel=True))
    return out


def context(case: Case):
    """(ctx, gaps) of ``case``, or None where the take has no room for it (no markers, too short)."""
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext
    from mocapfill_gui.engine.evaluation import cut_hard, labelled_only

    ctx = labelled_only(FillContext.from_take(load_take(case.file)))
    if not case.hard:
        return (ctx, find_gaps(ctx.positions).gaps) if ctx.n_markers else None
    if ctx.n_markers < HARD_MIN_MARKERS or ctx.n_frames < HARD_MIN_FRAMES:
        return None
    cut = cut_hard(ctx, np.random.default_rng(7))
    ctx = cut.ctx
    if case.relabel:
        ctx = replace(ctx, labels=[f"M{i:02d}" for i in range(ctx.n_markers)], names=())
    return ctx, cut.gaps


@dataclass
class Counts:
    gaps: int
    samples: int
    filled: set  # the gaps filled (and counted)


@dataclass
class Row:
    case: str
    n_gaps: int
    n_samples: int
    single: dict[str, Counts]
    auto: Counts
    auto_outcomes: list

    @property
    def best(self) -> str:
        return max(self.single, key=lambda m: (self.single[m].gaps, self.single[m].samples))


def count(case: Case, say: Callable[[str], None] = lambda s: None) -> Row | None:
    from mocapfill_gui.engine.api import FillOptions, GapFill
    from mocapfill_gui.engine.auto.choice import one_sided
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.registry import EXTRAPOLATING

    got = context(case)
    if got is None:
        return None
    ctx, gaps = got
    seen_once = one_sided(ctx, gaps)
    single: dict[str, Counts] = {}
    outcomes: list = []
    for m in (*SINGLE, "auto"):
        outcomes = fill_gaps(ctx, gaps, FillOptions(method=m, neighbour_poses=False))
        ok = {o.gap for o in outcomes if isinstance(o, GapFill)}
        if m in SINGLE and m not in EXTRAPOLATING:
            ok -= set(seen_once)
        single[m] = Counts(len(ok), sum(g.frames for g in ok), ok)
        say(f"{case.name}: {m} {len(ok)} of {len(gaps)}")
    auto = single.pop("auto")
    return Row(case.name, len(gaps), sum(g.frames for g in gaps), single, auto, outcomes)


def table(rows: list[Row]) -> str:
    lines = [
        "| take | gaps | samples | best alone | its gaps | its samples | auto gaps | auto samples |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        b = r.single[r.best]
        lines.append(
            f"| {r.case} | {r.n_gaps} | {r.n_samples} | {r.best} | {b.gaps} | {b.samples} | {r.auto.gaps} "
            f"| {r.auto.samples} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("only", nargs="*", help="cases whose name contains any of these")
    args = ap.parse_args()
    rows = []
    for case in cases():
        if args.only and not any(s in case.name for s in args.only):
            continue
        row = count(case)
        if row is not None:
            rows.append(row)
            print(table([row]).splitlines()[-1], flush=True)
    print(table(rows))


if __name__ == "__main__":
    main()
