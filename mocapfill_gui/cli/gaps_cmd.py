"""``mocapfill gaps FILE``: every gap of every marker, as a table or JSON."""

from __future__ import annotations

import json
import sys

from mocapfill_gui.core.gaps import GapReport, find_gaps
from mocapfill_gui.core.take import Take, load_take


def add_parser(sub) -> None:
    p = sub.add_parser(
        "gaps", help="list the gaps of a take", description="List every gap of every marker of a C3D take."
    )
    p.add_argument("file", metavar="FILE", help="C3D take")
    p.add_argument("--json", action="store_true", help="print a JSON array of gaps instead of a table")
    p.set_defaults(run=run)


def gap_rows(take: Take, report: GapReport) -> list[dict]:
    return [
        {
            "marker": take.labels[g.marker],
            "canonical": take.canonical[g.marker],
            "marker_index": g.marker,
            "start": g.start,
            "stop": g.stop,
            "frames": g.frames,
            "seconds": round(g.frames / take.rate, 6),
            "file_frame_start": take.first_frame + g.start,
        }
        for g in report.gaps
    ]


def describe_take(take: Take) -> str:
    return (
        f"{take.path.name}: {take.n_markers} markers, {take.n_frames} frames at {take.rate:g} Hz "
        f"({take.duration:.2f} s), units {take.units}"
    )


def warn_layout(take: Take) -> None:
    for w in take.layout.warnings:
        print(f"mocapfill: warning: {take.path}: {w}", file=sys.stderr)


def summary(take: Take, report: GapReport) -> str:
    markers_with_gaps = len({g.marker for g in report.gaps})
    lines = [
        f"{len(report.gaps)} gaps in {markers_with_gaps} of {take.n_markers} markers; "
        f"{100 * report.missing_fraction:.2f}% of samples missing"
    ]
    if report.longest is not None:
        g = report.longest
        n = f"{g.frames} frame{'s' if g.frames != 1 else ''}"
        lines.append(
            f"longest gap: {take.labels[g.marker]}, start {g.start}, stop {g.stop} ({n}, {g.frames / take.rate:.2f} s)"
        )
    if report.fully_missing:
        lines.append(
            "missing for the whole take (not gaps): " + ", ".join(take.labels[m] for m in report.fully_missing)
        )
    return "\n".join(lines)


def run(args) -> int:
    take = load_take(args.file)
    warn_layout(take)
    report = find_gaps(take.positions)
    rows = gap_rows(take, report)
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        print()
        return 0
    print(describe_take(take))
    if rows:
        width = max(6, max(len(r["marker"]) for r in rows))
        print(f"{'marker':<{width}}  {'start':>7}  {'stop':>7}  {'frames':>7}  {'seconds':>8}")
        for r in rows:
            print(f"{r['marker']:<{width}}  {r['start']:>7}  {r['stop']:>7}  {r['frames']:>7}  {r['seconds']:>8.3f}")
    print(summary(take, report))
    return 0
