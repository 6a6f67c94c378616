"""``mocapfill gaps FILE``: every gap of every marker, as a table or JSON.

Frames are the file's own numbers, first..last inclusive; the JSON also carries the 0-based
``start_index``/``stop_index`` (stop exclusive) for programs.
"""

from __future__ import annotations

import argparse
import json
import sys

from mocapfill_gui.cli.common import add_truncation_option, frames_text, pick_markers, pick_subject, read_take
from mocapfill_gui.cli.report import gap_fields
from mocapfill_gui.core.gaps import Gap, GapReport, find_gaps
from mocapfill_gui.core.take import Take


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill gaps``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = "List every gap of every marker of a C3D take."
    p.add_argument("file", metavar="FILE", help="C3D take")
    p.add_argument("--json", action="store_true", help="print a JSON array of gaps instead of a table")
    add_subject_options(p)
    add_truncation_option(p)
    p.set_defaults(run=run)


def add_subject_options(p) -> None:
    p.add_argument(
        "--markers", nargs="+", metavar="LABEL", help="only these markers (Ben:LWRA, or LWRA where it is unique)"
    )
    p.add_argument("--subject", metavar="NAME", help="only this actor's markers (takes with several subjects)")


def gap_rows(take: Take, gaps: list[Gap]) -> list[dict]:
    return [{**gap_fields(take, g), "canonical": take.canonical[g.marker]} for g in gaps]


def describe_take(take: Take) -> str:
    subjects = [s for s in take.subject_names if s]
    who = f", subjects {', '.join(subjects)}" if len(subjects) > 1 else ""
    last = take.frame_number(take.n_frames - 1) if take.n_frames else take.first_frame
    return (
        f"{take.path.name}: {take.n_markers} markers{who}, {take.n_frames} frames "
        f"({take.first_frame}..{last}) at {take.rate:g} Hz ({take.duration:.2f} s), units {take.units}"
    )


def warn_layout(take: Take) -> None:
    for w in take.layout.warnings:
        print(f"mocapfill: warning: {take.path}: {w}", file=sys.stderr)


def select_gaps(take: Take, report: GapReport, args) -> list[Gap]:
    subject = pick_subject(take, getattr(args, "subject", None))
    wanted = pick_markers(take, getattr(args, "markers", None), subject)
    return report.gaps if wanted is None else [g for g in report.gaps if g.marker in set(wanted)]


def summary(take: Take, report: GapReport, gaps: list[Gap] | None = None) -> str:
    gaps = report.gaps if gaps is None else gaps
    markers_with_gaps = len({g.marker for g in gaps})
    lines = [
        f"{len(gaps)} gaps in {markers_with_gaps} of {take.n_markers} markers; "
        f"{100 * report.missing_fraction:.2f}% of samples missing"
    ]
    longest = max(gaps, key=lambda g: g.frames, default=None)
    if longest is not None:
        g = longest
        n = f"{g.frames} frame{'s' if g.frames != 1 else ''}"
        lines.append(
            f"longest gap: {take.display_labels[g.marker]}, frames {frames_text(take, g.start, g.stop)} "
            f"({n}, {g.frames / take.rate:.2f} s)"
        )
    if report.fully_missing:
        lines.append(
            "missing for the whole take (not gaps): " + ", ".join(take.display_labels[m] for m in report.fully_missing)
        )
    return "\n".join(lines)


def run(args) -> int:
    take = read_take(args.file, args)
    warn_layout(take)
    report = find_gaps(take.positions)
    gaps = select_gaps(take, report, args)
    rows = gap_rows(take, gaps)
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        print()
        return 0
    print(describe_take(take))
    if rows:
        width = max(6, max(len(r["marker"]) for r in rows))
        print("frames as the file numbers them, first and last inclusive")
        print(f"{'marker':<{width}}  {'first':>7}  {'last':>7}  {'frames':>7}  {'seconds':>8}")
        for r in rows:
            print(
                f"{r['marker']:<{width}}  {r['first_frame']:>7}  {r['last_frame']:>7}  {r['frames']:>7}  "
                f"{r['seconds']:>8.3f}"
            )
    print(summary(take, report, gaps))
    return 0
