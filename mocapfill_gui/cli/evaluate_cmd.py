"""``mocapfill evaluate FILE``: hide known data, fill it with each method, print the errors.

Lets a technician see which method suits their own takes before trusting a batch fill.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from functools import partial

import numpy as np

from mocapfill_gui.cli.common import UsageError, check_prior_sources, pick_subject, positive_number
from mocapfill_gui.cli.fill_cmd import add_label_map_option
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine import (
    BODY_PARTS,
    METHODS,
    Cut,
    Family,
    FillContext,
    FillOptions,
    cut_markers,
    cut_scattered,
    evaluate,
    labelled_only,
    read_label_map,
    split_by_subject,
)

MAX_SCATTERED = 0.3  # hiding more than this of the visible samples leaves little to fill from
MAX_SECONDS = 60.0
MAX_CASES = 100


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill evaluate``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = "Cut gaps into the visible data of a take, fill them with each method and print the RMS error."
    p.add_argument("file", metavar="FILE", help="C3D take")
    p.add_argument("--markers", nargs="+", metavar="LABEL", help="markers to hide together (default: each body part)")
    p.add_argument("--seconds", nargs="+", default=[1.0, 2.0], help="gap lengths to test (default 1 2)")
    p.add_argument(
        "--scattered",
        metavar="FRACTION",
        help=f"also test scattered occlusions hiding this fraction of the visible samples (at most {MAX_SCATTERED:g})",
    )
    p.add_argument(
        "--methods",
        nargs="+",
        choices=list(METHODS),
        default=[m for m, info in METHODS.items() if info.family != Family.AUTO][::-1],
    )
    p.add_argument("--prior", nargs="+", metavar="DB_OR_C3D", help="prior database, C3D files or folders")
    p.add_argument("--subject", metavar="NAME", help="evaluate this actor only (default: each subject in turn)")
    add_label_map_option(p)
    p.add_argument("--cases", default=3, help=f"random placements per scenario (default 3, at most {MAX_CASES})")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(run=run)


def check_args(args) -> None:
    """Every option checked before the take is read (a bad one is exit 2, never minutes of work)."""
    args.seconds = [positive_number(s, "--seconds", most=MAX_SECONDS) for s in args.seconds]
    if args.scattered is not None:
        args.scattered = positive_number(args.scattered, "--scattered", most=MAX_SCATTERED)
    args.cases = int(positive_number(args.cases, "--cases", whole=True, most=MAX_CASES))
    check_prior_sources(args.prior)


def run(args) -> int:
    check_args(args)
    take = load_take(args.file)
    longest = max(args.seconds)
    if longest * take.rate * 2 > take.n_frames:
        raise UsageError(f"--seconds {longest:g}: {take.path.name} lasts {take.duration:.2f} s, too short to cut "
                         f"a {longest:g} s gap into its visible data")  # fmt: skip
    subject = pick_subject(take, args.subject)
    label_map = read_label_map(args.label_map) if args.label_map else ()
    whole = FillContext.from_take(take)
    parts = [p for p in split_by_subject(whole) if subject is None or p.subject == subject]
    for part in parts:
        if len(parts) > 1 or subject is not None:
            print(f"subject {part.subject or '(markers of no subject)'}:")
        _evaluate(args, take.path.name, labelled_only(part.ctx), label_map)
    return 0


def _evaluate(args, name: str, ctx: FillContext, label_map) -> None:
    if args.markers:
        unknown = [m for m in args.markers if m not in ctx.labels]
        if unknown:
            raise TakeError(ctx.source_path, f"no marker named {', '.join(unknown)} in this take")
        parts = {" ".join(args.markers): tuple(args.markers)}
    else:
        parts = {k: v for k, v in BODY_PARTS.items() if any(l in ctx.labels for l in v)}
        parts.update({f"one marker {l}": (l,) for l in ("LWRA", "LFHD", "RKNE") if l in ctx.labels})
        if not parts:
            parts = {f"one marker {ctx.labels[0]}": (ctx.labels[0],)} if ctx.labels else {}
    scenarios: list[tuple[str, Callable[[np.random.Generator], Cut | None]]] = [
        (f"{part} {s:g} s", partial(cut_markers, ctx, markers, s))
        for part, markers in parts.items()
        for s in args.seconds
    ]
    if args.scattered:
        scenarios.append(
            (f"scattered {100 * args.scattered:g}%", lambda rng: cut_scattered(ctx, args.scattered, 0.3, rng))
        )
    print(f"{name}: RMS error in mm over the hidden samples ({args.cases} placements each)")
    width = max([len(n) for n, _ in scenarios] + [8])
    print(f"{'scenario':<{width}}  " + "  ".join(f"{m:>9}" for m in args.methods))
    starred = False
    for label, make in scenarios:
        rng = np.random.default_rng(args.seed)
        cuts = [c for c in (make(rng) for _ in range(args.cases)) if c is not None]
        if not cuts:
            print(f"{label:<{width}}  (no stretch where these markers are all visible long enough)")
            continue
        cells = []
        for m in args.methods:
            opts = FillOptions(
                method=m, prior=list(args.prior) if args.prior else None, label_map=label_map, neighbour_poses=False
            )
            scores = [evaluate(c, opts) for c in cuts]
            filled = sum(s.filled for s in scores)
            removed = sum(s.removed for s in scores)
            if not filled:
                cells.append(f"{'unfilled':>9}")
                continue
            rmse = ctx.to_mm * np.sqrt(sum(s.rmse**2 * s.filled for s in scores if s.filled) / filled)
            cells.append(f"{rmse:>8.1f}" + ("*" if filled < removed else " "))
            starred |= filled < removed
        print(f"{label:<{width}}  " + "  ".join(cells))
    if starred:
        print("* some hidden samples could not be filled by that method")
