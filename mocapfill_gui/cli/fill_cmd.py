"""``mocapfill fill FILE -o OUT``: batch fill, every fill counts as accepted."""

from __future__ import annotations

import sys

from mocapfill_gui.cli.gaps_cmd import describe_take, warn_layout
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.registry import METHODS


def add_parser(sub) -> None:
    d = FillOptions()
    p = sub.add_parser(
        "fill",
        help="fill every gap a method can fill and write a cleaned C3D",
        description="Fill gaps of a C3D take and write a cleaned copy; the input is never modified.",
    )
    p.add_argument("file", metavar="FILE", help="C3D take to fill")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="cleaned C3D to write")
    p.add_argument("--method", choices=list(METHODS), default="auto", help="fill method (default: auto)")
    p.add_argument("--max-gap", type=float, metavar="SECONDS", help="leave gaps longer than this unfilled")
    p.add_argument("--markers", nargs="+", metavar="LABEL", help="fill only these markers (canonical labels)")
    p.add_argument("--donors", nargs="+", metavar="LABEL", help="donor markers for pattern (1) or rigid (3 or more)")
    p.add_argument("--prior", nargs="+", metavar="DB_OR_C3D", help="prior database, C3D files or folders of them")
    p.add_argument("--k", type=int, default=d.k, help=f"neighbour poses per frame (default {d.k})")
    p.add_argument("--w-pose", type=float, default=d.w_pose, help=f"weight of the pose prior (default {d.w_pose:g})")
    p.add_argument(
        "--w-motion", type=float, default=d.w_motion, help=f"weight of the motion prior (default {d.w_motion:g})"
    )
    p.add_argument("--w-smooth", type=float, default=d.w_smooth, help=f"weight of smoothness (default {d.w_smooth:g})")
    p.add_argument("--no-self-prior", action="store_true", help="do not use the take's own complete frames as prior")
    p.add_argument("--overwrite", action="store_true", help="allow replacing an existing output, even the input")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the summary")
    p.set_defaults(run=run)


def options_from_args(args) -> FillOptions:
    if args.k < 1:
        raise SystemExit("mocapfill fill: error: --k must be at least 1")
    return FillOptions(
        method=args.method,
        donors=tuple(args.donors) if args.donors else None,
        max_gap_s=args.max_gap,
        k=args.k,
        w_pose=args.w_pose,
        w_motion=args.w_motion,
        w_smooth=args.w_smooth,
        self_prior=not args.no_self_prior,
        prior=list(args.prior) if args.prior else None,
    )


def _progress(fraction: float, message: str) -> None:
    if sys.stderr.isatty():
        print(f"\r{100 * fraction:5.1f}% {message[:60]:<60}", end="", file=sys.stderr, flush=True)


def run(args) -> int:
    options = options_from_args(args)
    take = load_take(args.file)
    warn_layout(take)
    report = find_gaps(take.positions)
    gaps = report.gaps
    if args.markers:
        unknown = [m for m in args.markers if m not in take.canonical]
        if unknown:
            raise TakeError(take.path, f"no marker named {', '.join(unknown)} in this take")
        wanted = {take.canonical.index(m) for m in args.markers}
        gaps = [g for g in gaps if g.marker in wanted]
    ctx = FillContext.from_take(take)
    try:
        outcomes = fill_gaps(ctx, gaps, options, progress=_progress)
    except (ValueError, OSError) as e:
        raise TakeError(take.path, f"fill failed: {e}") from None
    if sys.stderr.isatty():
        print(file=sys.stderr)
    fills = {o.gap: o.values for o in outcomes if isinstance(o, GapFill)}
    if not args.quiet:
        print(describe_take(take))
        print("gaps as start:stop, 0-based frame indices, stop exclusive")
        for o in outcomes:
            g = o.gap
            where = f"{take.labels[g.marker]} {g.start}:{g.stop} ({g.frames / take.rate:.2f} s)"
            if isinstance(o, GapFill):
                q = f", est. error {o.quality:.1f} {take.units}" if o.quality is not None else ""
                donors = f", donors {' '.join(o.donors)}" if o.donors else ""
                print(f"filled      {where}: {o.method}{donors}{q}")
            else:
                print(f"not filled  {where}: {o.reason}")
    out = export_take(take, fills, args.output, overwrite=args.overwrite)
    samples_missing = int(sum(g.frames for g in gaps))
    print(
        f"filled {len(fills)} of {len(gaps)} gaps ({out.samples} of {samples_missing} missing samples) "
        f"with {options.method}; wrote {out.path}"
    )
    return 0
