"""``mocapfill fill FILE -o OUT``: batch fill, every fill counts as accepted (unless ``--max-quality``)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

from mocapfill_gui.cli.check_cmd import add_kinds_option, parse_kinds
from mocapfill_gui.cli.common import (
    UsageError,
    add_truncation_option,
    check_prior_sources,
    frames_text,
    length_text,
    parse_length_mm,
    parse_max_gap,
    pick_markers,
    pick_subject,
    read_take,
)
from mocapfill_gui.cli.gaps_cmd import add_subject_options, describe_take, select_gaps, warn_layout
from mocapfill_gui.cli.outputs import distinct
from mocapfill_gui.cli.report import Decision, build_report, summary_line
from mocapfill_gui.cli.take_fill import DEFAULT_FIX_CONFIDENCE, FixRequest, apply_fixes, fill_take
from mocapfill_gui.core.errors import ExportError, TakeError
from mocapfill_gui.core.export import check_output, export_take, write_atomically
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.output_set import Outputs
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import METHODS, UNIT_SCALE, FillOptions, Finding, GapFill, read_label_map
from mocapfill_gui.review.provenance import request_settings


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill fill``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = "Fill gaps of a C3D take and write a cleaned copy; the input is never modified."
    p.add_argument("file", metavar="FILE", help="C3D take to fill")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="cleaned C3D to write")
    add_fill_options(p)
    add_subject_options(p)
    p.add_argument("--donors", nargs="+", metavar="LABEL", help="donor markers for pattern (1) or rigid (3 or more)")
    p.add_argument("--report", metavar="REPORT.json", help="write a JSON report with one record per gap")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout (the summary on stderr)")
    p.add_argument("--overwrite", action="store_true", help="allow replacing an existing output, even the input")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the summary")
    p.set_defaults(run=run)


def add_fill_options(p) -> None:
    """How a take is filled: shared by ``fill`` and ``batch``, so both fill alike."""
    d = FillOptions()
    p.add_argument("--method", choices=list(METHODS), default="auto", help="fill method (default: auto)")
    p.add_argument(
        "--max-gap",
        metavar="LENGTH",
        help="leave gaps longer than this unfilled: seconds (1.5 or 1.5s) or frames (120f)",
    )
    p.add_argument("--prior", nargs="+", metavar="DB_OR_C3D", help="prior database, C3D files or folders of them")
    add_label_map_option(p)
    p.add_argument("--k", type=int, default=d.k, help=f"neighbour poses per frame (default {d.k})")
    p.add_argument("--w-pose", type=float, default=d.w_pose, help=f"weight of the pose prior (default {d.w_pose:g})")
    p.add_argument(
        "--w-motion", type=float, default=d.w_motion, help=f"weight of the motion prior (default {d.w_motion:g})"
    )
    p.add_argument("--w-smooth", type=float, default=d.w_smooth, help=f"weight of smoothness (default {d.w_smooth:g})")
    p.add_argument(
        "--w-skeleton",
        type=float,
        default=d.w_skeleton,
        help="weight of the distances a filled marker keeps to the markers of its own and adjacent segments "
        f"(default {d.w_skeleton:g}; 0 switches it off)",
    )
    p.add_argument(
        "--no-self-prior", action="store_true", help="do not use the take's own frames (partial ones too) as prior"
    )
    p.add_argument(
        "--max-quality",
        metavar="LENGTH",
        help="leave fills whose error may be worse than this missing: the upper end of the fill's 80 %% error "
        "range is compared, a group's as one unit (20 = 20 mm; or 2cm, 0.02m)",
    )
    p.add_argument(
        "--calibration",
        metavar="TABLE",
        help="calibration table the error ranges are stated from (mocapfill calibrate; default: "
        "$MOCAPFILL_CALIBRATION, else the table shipped with mocapfill)",
    )
    add_truncation_option(p)
    add_kinds_option(p, "--fix", "before filling, check the take and fix these faults (mocapfill check)", None)
    p.add_argument(
        "--fix-confidence",
        type=float,
        default=DEFAULT_FIX_CONFIDENCE,
        metavar="P",
        help=f"--fix applies the findings at least this confident, 0 to 1 (default {DEFAULT_FIX_CONFIDENCE:g})",
    )


def fixes_from_args(args) -> FixRequest:
    """What ``--fix`` and ``--fix-confidence`` ask for; usage errors for a bad kind or confidence."""
    c = args.fix_confidence
    if not (math.isfinite(c) and 0.0 <= c <= 1.0):
        raise UsageError(f"--fix-confidence must be between 0 and 1, not {c:g}")
    if args.fix is None and c != DEFAULT_FIX_CONFIDENCE:
        raise UsageError("--fix-confidence needs --fix KINDS (swaps, spikes, fragments)")
    return FixRequest(parse_kinds(args.fix, "--fix"), c)


def add_label_map_option(p) -> None:
    p.add_argument(
        "--label-map",
        metavar="FILE",
        help="take label -> database label pairs, for a prior whose labels differ only in names",
    )


def _weight(value: float, option: str) -> float:
    if not math.isfinite(value) or value < 0:
        raise UsageError(f"{option} must be zero or a positive number, not {value:g}")
    return value


def _check_donors(method: str, donors: list[str] | None) -> None:
    """``--donors`` only where the method borrows from donors, and as many as it takes."""
    if not donors:
        return
    info = METHODS[method]
    if not info.takes_donors:
        takers = " or ".join(m.name for m in METHODS.values() if m.takes_donors)
        raise UsageError(f"--donors is for --method {takers}; --method {method} takes no donors")
    n = len(donors)
    if info.max_donors is not None and info.min_donors == info.max_donors != n:
        raise UsageError(f"--method {method} follows exactly {info.min_donors} donor, not {n}")
    if n < info.min_donors:
        raise UsageError(f"--method {method} needs at least {info.min_donors} donors, not {n}")


def options_from_args(args) -> FillOptions:
    if args.k < 1:
        raise UsageError("--k must be at least 1")
    _check_donors(args.method, getattr(args, "donors", None))
    check_prior_sources(args.prior)
    max_s, max_frames = parse_max_gap(args.max_gap) if args.max_gap is not None else (None, None)
    return FillOptions(
        method=args.method,
        donors=tuple(args.donors) if getattr(args, "donors", None) else None,
        max_gap_s=max_s,
        max_gap_frames=max_frames,
        k=args.k,
        w_pose=_weight(args.w_pose, "--w-pose"),
        w_motion=_weight(args.w_motion, "--w-motion"),
        w_smooth=_weight(args.w_smooth, "--w-smooth"),
        w_skeleton=_weight(args.w_skeleton, "--w-skeleton"),
        self_prior=not args.no_self_prior,
        prior=list(args.prior) if args.prior else None,
        label_map=read_label_map(args.label_map) if args.label_map else (),
        neighbour_poses=False,  # nothing here shows them; on a long take they would cost gigabytes
        calibration=_calibration(getattr(args, "calibration", None)),
    )


def _calibration(path: str | None) -> str | None:
    """The table, read now: a bad one is an error before any take is read."""
    from mocapfill_gui.engine.ranges import table_for

    if path is not None:
        table_for(path)
    return path


class _Progress:
    """A progress line rewritten in place on a terminal; elsewhere (a log, a pipe, a cluster job)
    a plain line when the stage changes or every PLAIN_EVERY_S, so long work is never silent."""

    PLAIN_EVERY_S = 10.0

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.last, self.stage = 0.0, ""

    def __call__(self, fraction: float, message: str) -> None:
        if self.tty:
            print(f"\r{100 * fraction:5.1f}% {message[:60]:<60}", end="", file=sys.stderr, flush=True)
            return
        stage = message.split(":", 1)[0]
        now = time.monotonic()
        if stage != self.stage or now - self.last >= self.PLAIN_EVERY_S:
            self.stage, self.last = stage, now
            print(f"mocapfill: {100 * fraction:5.1f}% {message}", file=sys.stderr, flush=True)


def _line(take: Take, d: Decision) -> str:
    o, g = d.outcome, d.outcome.gap
    where = f"{take.display_labels[g.marker]} {frames_text(take, g.start, g.stop)} ({g.frames / take.rate:.2f} s)"
    if not isinstance(o, GapFill):
        return f"not filled   {where}: {o.reason}"
    donors = f", donors {' '.join(o.donors)}" if o.donors else ""
    q = f", est. error {length_text(d.quality_mm)}"
    if o.error_range is not None:
        scale = UNIT_SCALE.get(take.units, 1.0)
        q = f", error {o.error_range.marker.text(scale, 1)} mm"
        if o.error_range.group is not None:
            q += f" (its group of {o.error_range.group_size}: {o.error_range.group.text(scale, 1)} mm)"
    if d.written:
        return f"filled       {where}: {o.method}{donors}{q}"
    return f"not written  {where}: {o.method}{donors}: {d.reason}"


def _report_path(args, take_path: Path) -> Path | None:
    if not args.report:
        return None
    try:
        return check_output(args.report, take_path, args.overwrite)
    except ExportError as e:
        raise ExportError(
            e.path, e.problem.replace("without --overwrite", "without --overwrite (the report)")
        ) from None


def _fix_line(take: Take, f: Finding) -> str:
    names = " ".join(take.display_labels[m] for m in f.markers)
    return (
        f"fixed        {f.kind} {names} {frames_text(take, f.start, f.stop)}: {f.fix} (confidence {f.confidence:.2f})"
    )


def _check_outputs(args) -> Path | None:
    """Before the take is read: the cleaned take and the report are two files, the report is not
    the input (the cleaned take may be, with --overwrite), and both may be written. Returns the
    report's path."""
    distinct([("-o", args.output), ("--report", args.report)])
    distinct([("--report", args.report), ("the input take", args.file)])
    given = Path(args.file).expanduser().absolute()
    check_output(args.output, given, args.overwrite)
    return _report_path(args, given)


def run(args) -> int:
    options = options_from_args(args)
    fix_request = fixes_from_args(args)
    max_q = parse_length_mm(args.max_quality, "--max-quality") if args.max_quality is not None else None
    report_path = _check_outputs(args)
    take = read_take(args.file, args)
    warn_layout(take)
    fixed = apply_fixes(take, fix_request)
    take = fixed.take  # the gaps are those left after the fixes: a cut spike is one
    gaps = select_gaps(take, find_gaps(take.positions), args)
    if options.donors:  # named as the engine knows them: Ben:LWRB where actors share the take
        donors = pick_markers(take, list(options.donors), pick_subject(take, args.subject))
        options = replace(options, donors=tuple(take.display_labels[m] for m in donors or []))
    try:
        done = fill_take(take, gaps, options, max_q, progress=_Progress())
    except (ValueError, OSError) as e:
        raise TakeError(take.path, f"fill failed: {e}") from None
    if sys.stderr.isatty():
        print(file=sys.stderr)
    decisions, fills = done.decisions, done.fills
    human = sys.stderr if args.json else sys.stdout
    if not args.quiet and not args.json:
        print(describe_take(take))
        print("frames as the file numbers them, first..last inclusive; errors in mm")
        for f in fixed.applied:
            print(_fix_line(take, f))
        if fixed.skipped:
            print(f"not fixed    {len(fixed.skipped)} finding(s) below --fix-confidence {fix_request.min_confidence:g}")
        for d in decisions:
            print(_line(take, d))
    with Outputs() as outputs:  # the cleaned take and its report together, or neither
        out = export_take(take, fills, args.output, overwrite=args.overwrite, outputs=outputs)
        report = build_report(
            take,
            decisions,
            options.method,
            str(out.path),
            max_q,
            request_settings(options),
            fixed.applied if fix_request.kinds else None,
        )
        if report_path is not None:
            text = (json.dumps(report, indent=1) + "\n").encode()
            write_atomically(report_path, text, overwrite=args.overwrite, outputs=outputs)
        outputs.publish()
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
    print(summary_line(report, str(out.path)), file=human)
    if report_path is not None:
        print(f"report: {report_path}", file=human)
    return 0
