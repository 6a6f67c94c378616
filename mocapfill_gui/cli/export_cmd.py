"""``mocapfill export TAKE --trc OUT.trc | --csv OUT.csv | --c3d OUT.c3d``: the reviewed take.

What is exported is the take with the fixes and fills accepted in its review (the autosave beside
the take, as the GUI left it); candidates still waiting and rejected fills stay missing, and
findings not accepted leave their samples as recorded. The
review is only read, never changed. Without a review the take is written as recorded.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mocapfill_gui.cli.common import UsageError, add_truncation_option, pick_subject, read_take
from mocapfill_gui.cli.outputs import distinct
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.export import check_output, export_take
from mocapfill_gui.core.export_text import export_text
from mocapfill_gui.core.output_set import Outputs
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED
from mocapfill_gui.review.store import read_review
from mocapfill_gui.review.summary import fixes_text


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill export``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = (
        "Write the take with the fills accepted in its review (autosave beside the take) as TRC "
        "(OpenSim), CSV or a cleaned C3D. Waiting candidates and rejected fills stay missing."
    )
    p.add_argument("file", metavar="TAKE", help="C3D take (its review is read from TAKE.mocapfill/)")
    p.add_argument("--trc", metavar="OUT.trc", help="marker trajectories as TRC, as OpenSim reads them")
    p.add_argument("--csv", metavar="OUT.csv", help="marker trajectories as CSV (one row per frame)")
    p.add_argument("--c3d", metavar="OUT.c3d", help="the cleaned C3D (the original file with the accepted fills)")
    p.add_argument(
        "--subject", metavar="NAME", help="TRC/CSV: only this actor's markers, named without the subject prefix"
    )
    p.add_argument("--overwrite", action="store_true", help="allow replacing existing outputs")
    add_truncation_option(p)
    p.set_defaults(run=run)


def _check_outputs(args) -> None:
    """Before the take is read: three outputs, three files; the text exports never the input (the
    cleaned C3D may be, with --overwrite); each may be written."""
    distinct([("--trc", args.trc), ("--csv", args.csv), ("--c3d", args.c3d)])
    distinct([("--trc", args.trc), ("--csv", args.csv), ("the input take", args.file)])
    given = Path(args.file).expanduser().absolute()
    for out in (args.trc, args.csv, args.c3d):
        if out:
            check_output(out, given, args.overwrite)


def run(args) -> int:
    if not (args.trc or args.csv or args.c3d):
        raise UsageError("give at least one of --trc OUT.trc, --csv OUT.csv or --c3d OUT.c3d")
    _check_outputs(args)
    take = read_take(args.file, args)
    for w in take.layout.warnings:
        print(f"mocapfill: warning: {take.path}: {w}", file=sys.stderr)
    subject = pick_subject(take, args.subject)
    try:
        session, folder = read_review(take)
    except ValueError as e:
        raise TakeError(take.path, f"its review cannot be read: {e}") from None
    take = session.fixed_take(take)  # the accepted fixes: swapped back, cut, fragments labelled
    fills = session.accepted_fills()
    c = session.counts()
    if folder is None:
        print(f"{take.path.name}: no review found; exporting the take as recorded (no fills)")
    else:
        print(
            f"{take.path.name}: review in {folder}: {c[ACCEPTED]} accepted fills are exported; "
            f"{c[CANDIDATE]} waiting candidates, {c[REJECTED]} rejected and {c[UNFILLED]} unfilled gaps stay missing"
        )
        fixes = fixes_text(session)
        if fixes:
            print(f"findings: {fixes}")
    if subject is not None:
        markers = [i for i, s in enumerate(take.subject_of) if s == subject]
        names = [take.canonical[i] for i in markers]
    else:
        markers, names = None, None
        if take.multi_subject and (args.trc or args.csv):
            print(
                f"note: {len(take.subject_names)} subjects; markers are named Ben:LWRA-style. An OpenSim model "
                "takes one actor: use --subject NAME for one file per actor.",
            )
    said = []
    with Outputs() as outputs:  # every output, or none
        for kind, out in (("trc", args.trc), ("csv", args.csv)):
            if out:
                r = export_text(take, fills, out, kind, markers=markers, names=names, overwrite=args.overwrite,
                                outputs=outputs)  # fmt: skip
                said.append(f"wrote {r.path}: {r.markers} markers, {r.frames} frames, {r.fills} fills "
                            f"({r.samples} samples)")  # fmt: skip
        if args.c3d:
            if subject is not None:
                fills = {g: v for g, v in fills.items() if take.subject_of[g.marker] == subject}
            r3 = export_take(take, fills, args.c3d, overwrite=args.overwrite, outputs=outputs)
            said.append(f"wrote {r3.path}: {r3.gaps} fills ({r3.samples} samples); everything else as in the input")
        outputs.publish()
    for line in said:
        print(line)
    return 0
