"""``mocapfill calibrate ARCHIVE... -o TABLE``: learn the error ranges' table from a lab's own takes.

Gaps are cut into the visible data of the clean takes (engine/ranges/cases.py), filled with
every method, and the table is learned leave-one-actor-out (engine/ranges/learn.py); the
honesty of its ranges on each actor, judged by a table learned without that actor, is
printed. Fills use the table with ``--calibration TABLE`` or ``MOCAPFILL_CALIBRATION``.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

from mocapfill_gui.cli.common import UsageError, positive_number
from mocapfill_gui.core.errors import MocapfillError, TakeError
from mocapfill_gui.core.export import check_output
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine import FillContext, FillOptions, labelled_only
from mocapfill_gui.engine.ranges import (
    METHODS,
    ArchiveTake,
    RecordFile,
    archive_cases,
    examples,
    judge_table,
    learn_table,
    records_of,
    summarise,
)

ACTOR_FROM = ("file", "folder", "subject")
MAX_CASES = 50


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill calibrate``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = (
        "Cut gaps into clean takes, fill them with every method and learn how wrong each method's estimate "
        "is, leave-one-actor-out; writes the table fills state their error ranges from."
    )
    p.add_argument("archive", nargs="*", metavar="ARCHIVE", help="clean C3D takes or folders of them")
    p.add_argument("-o", "--output", required=True, metavar="TABLE", help="calibration table to write (JSON)")
    p.add_argument("--methods", nargs="+", choices=list(METHODS), default=list(METHODS))
    p.add_argument(
        "--actor-from",
        choices=ACTOR_FROM,
        default="file",
        help="who is in a take: each file its own actor (default), the folder it is in, or its subject names; "
        "a take is judged only by what was learned from the other actors",
    )
    p.add_argument("--cases", default=2, help=f"placements per kind of gap and take (default 2, at most {MAX_CASES})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--records",
        metavar="FILE.jsonl",
        help="keep every measured fill here as it comes; a run stopped and started again resumes from it, "
        "and with no ARCHIVE the table is learned from it alone",
    )
    p.add_argument("--overwrite", action="store_true", help="allow replacing an existing table")
    p.set_defaults(run=run)


def _takes(sources: list[str], actor_from: str) -> list[ArchiveTake]:
    from mocapfill_gui.cli.batch_run import discover

    paths = [j.source for j in discover(sources, Path("/nonexistent-output-root"))]
    out = []
    for p in paths:
        take = load_take(p)
        ctx = labelled_only(FillContext.from_take(take))
        if actor_from == "folder":
            actor = str(p.parent)
        elif actor_from == "subject":
            names = sorted({s for s in take.subject_of if s})
            actor = "+".join(names) if names else p.stem
        else:
            actor = str(p)
        out.append(ArchiveTake(str(p), ctx, actor))
    return out


def run(args) -> int:
    cases = int(positive_number(args.cases, "--cases", whole=True, most=MAX_CASES))
    if not args.archive and not args.records:
        raise UsageError("give the clean takes to learn from (ARCHIVE...), or --records of an earlier run")
    out = check_output(args.output, Path(args.records or args.archive[0]), args.overwrite)
    store = RecordFile(args.records) if args.records else None
    records = list(store.records) if store is not None else []
    if args.archive:
        takes = _takes(args.archive, args.actor_from)
        if len({t.actor for t in takes}) < 2:
            raise UsageError(
                "calibrate needs takes of at least two actors (it learns leave-one-actor-out); "
                f"--actor-from {args.actor_from} found one"
            )
        for case in archive_cases(takes, cases, args.seed):
            for m in args.methods:
                if store is not None and (case.name, m, "") in store.done:
                    continue
                try:
                    got = records_of(case, FillOptions(method=m, prior=list(case.prior), neighbour_poses=False))
                except MocapfillError as e:  # a prior that cannot be built for this case: no evidence from it
                    print(f"mocapfill calibrate: {case.name}: {m}: {e.problem}", file=sys.stderr)
                    continue
                if store is not None:
                    store.add(case, m, "", got)
                records += [(r, "") for r in got]
            print(f"mocapfill calibrate: {case.name}: measured", file=sys.stderr, flush=True)
    if not records:
        raise TakeError(", ".join(args.archive) or args.records, "no fill could be measured: nothing to learn from")
    actors = sorted({r.actor for r, _ in records})
    if len(actors) < 2:
        raise UsageError("the records hold fills of one actor only: leave-one-actor-out needs two or more")
    table = learn_table(records, about={"takes": sorted({r.case.rsplit("/", 2)[0] for r, _ in records})})
    print_honesty(records, actors)
    table.save(out)
    print(f"wrote {out}: fills use it with --calibration {out} (or MOCAPFILL_CALIBRATION={out})")
    return 0


def _is(method: str, level: str, j) -> bool:
    return j.example.subject.method == method and j.example.subject.level == level


def print_honesty(records, actors: list[str]) -> None:
    """Each actor's ranges from a table learned without that actor: the share inside, per method."""
    exs = examples(records)
    judged = []
    for a in actors:
        judged += judge_table(learn_table([x for x in records if x[0].actor != a]), [e for e in exs if e.actor == a])
    print("leave-one-actor-out: share of true errors inside the stated 80 % range (median upper/lower)")
    print(f"{'method':<8} {'lone gaps':>18} {'groups':>18} {'markers in groups':>18}")
    for m in METHODS:
        cells = []
        for level in ("gap", "group", "member"):
            s = summarise(judged, partial(_is, m, level))
            cells.append(f"{100 * s.inside:.0f} % ({s.ratio:.1f}x) n={s.n}" if s else "-")
        print(f"{m:<8} " + " ".join(f"{c:>18}" for c in cells))
