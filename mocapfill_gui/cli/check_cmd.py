"""``mocapfill check TAKE``: faults beyond gaps -- label swaps, spikes, unlabelled fragments -- as a table or JSON.

Each finding names its markers and frames (the file's own numbers, first..last inclusive; the JSON
also carries the 0-based ``start_index``/``stop_index``), the fix it proposes, a confidence and its
basis in words. Nothing is written; ``mocapfill fill --fix`` applies them.
"""

from __future__ import annotations

import argparse
import json
import sys

from mocapfill_gui.cli.common import UsageError, add_truncation_option, frames_text, pick_subject, read_take
from mocapfill_gui.cli.gaps_cmd import describe_take, warn_layout
from mocapfill_gui.cli.report import finding_record
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import FINDING_KINDS, FillContext, Finding, FindingKind, check_take

KIND_WORDS = {"swaps": FindingKind.SWAP, "spikes": FindingKind.SPIKE, "fragments": FindingKind.FRAGMENT}


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill check``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = (
        "Check a C3D take for label swaps, spikes and unlabelled fragments that continue a marker "
        "through its gap; list each with its frames, the fix it proposes and a confidence. Nothing is written."
    )
    p.add_argument("file", metavar="TAKE", help="C3D take")
    p.add_argument("--json", action="store_true", help="print a JSON array of findings instead of a table")
    add_kinds_option(p, "--kinds", "what to look for", default="swaps,spikes,fragments")
    p.add_argument("--subject", metavar="NAME", help="only findings on this actor's markers")
    add_truncation_option(p)
    p.set_defaults(run=run)


def add_kinds_option(p, flag: str, what: str, default: str | None) -> None:
    shown = f" (default {default})" if default else ""
    p.add_argument(
        flag, metavar="KINDS", default=default, help=f"{what}: swaps, spikes, fragments, comma-separated{shown}"
    )


def parse_kinds(text: str | None, option: str) -> tuple[FindingKind, ...]:
    """``swaps,spikes`` as the kinds of finding they name; a usage error for anything else."""
    if text is None:
        return ()
    words = [w.strip().lower() for w in str(text).split(",") if w.strip()]
    bad = [w for w in words if w not in KIND_WORDS]
    if bad or not words:
        raise UsageError(f"{option} takes swaps, spikes and fragments (comma-separated), not {text!r}")
    return tuple(k for k in FINDING_KINDS if k in {KIND_WORDS[w] for w in words})


def find(take: Take, kinds) -> list[Finding]:
    return check_take(FillContext.from_take(take), kinds)


def run(args) -> int:
    kinds = parse_kinds(args.kinds, "--kinds")
    take = read_take(args.file, args)
    warn_layout(take)
    subject = pick_subject(take, args.subject)
    found = find(take, kinds)
    if subject is not None:
        found = [f for f in found if take.subject_of[f.target] == subject]
    if args.json:
        json.dump([finding_record(take, f) for f in found], sys.stdout, indent=1)
        print()
        return 0
    print(describe_take(take))
    if found:
        print("frames as the file numbers them, first and last inclusive")
        names = take.display_labels
        cells = [
            (str(f.kind), " ".join(names[m] for m in f.markers), frames_text(take, f.start, f.stop)) for f in found
        ]
        wk, wm, wf = (max(len(c[i]) for c in cells) for i in range(3))
        for (kind, markers, frames), f in zip(cells, found):
            print(f"{kind:<{wk}}  {markers:<{wm}}  {frames:>{wf}}  {f.fix:<18}  {f.confidence:4.2f}  {f.basis}")
    counts = {k: sum(f.kind == k for f in found) for k in kinds}
    print(f"{len(found)} finding{'s' if len(found) != 1 else ''}: " + ", ".join(f"{n} {k}" for k, n in counts.items()))
    return 0
