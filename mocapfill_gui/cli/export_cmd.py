"""``mocapfill export TAKE --trc OUT.trc | --csv OUT.csv | --c3d OUT.c3d``: the reviewed take.

What is exported is the take with the fills accepted in its review (the autosave beside the
take, as the GUI left it); candidates still waiting and rejected fills stay missing. The
review is only read, never changed. Without a review the take is written as recorded.
"""

from __future__ import annotations

import argparse
import sys

from mocapfill_gui.cli.common import UsageError, pick_subject
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.export_text import export_text
from mocapfill_gui.core.take import load_take
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED
from mocapfill_gui.review.store import read_review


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
    p.set_defaults(run=run)


def run(args) -> int:
    if not (args.trc or args.csv or args.c3d):
        raise UsageError("give at least one of --trc OUT.trc, --csv OUT.csv or --c3d OUT.c3d")
    take = load_take(args.file)
    for w in take.layout.warnings:
        print(f"mocapfill: warning: {take.path}: {w}", file=sys.stderr)
    subject = pick_subject(take, args.subject)
    try:
        session, folder = read_review(take)
    except ValueError as e:
        raise TakeError(take.path, f"its review cannot be read: {e}") from None
    fills = session.accepted_fills()
    c = session.counts()
    if folder is None:
        print(f"{take.path.name}: no review found; exporting the take as recorded (no fills)")
    else:
        print(
            f"{take.path.name}: review in {folder}: {c[ACCEPTED]} accepted fills are exported; "
            f"{c[CANDIDATE]} waiting candidates, {c[REJECTED]} rejected and {c[UNFILLED]} unfilled gaps stay missing"
        )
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
    for kind, out in (("trc", args.trc), ("csv", args.csv)):
        if out:
            r = export_text(take, fills, out, kind, markers=markers, names=names, overwrite=args.overwrite)
            print(f"wrote {r.path}: {r.markers} markers, {r.frames} frames, {r.fills} fills ({r.samples} samples)")
    if args.c3d:
        if subject is not None:
            fills = {g: v for g, v in fills.items() if take.subject_of[g.marker] == subject}
        r3 = export_take(take, fills, args.c3d, overwrite=args.overwrite)
        print(f"wrote {r3.path}: {r3.gaps} fills ({r3.samples} samples); everything else as in the input")
    return 0
