"""Accuracy benchmark: RMSE (mm) of every method on gaps cut into the real takes.

Leave-one-actor-out: each test take is filled with a prior made of the other actors' takes
(85_02 and 85_12 are one actor), plus its own frames unless --no-self-prior. Cases are cut
with a fixed seed; one case per test take per row unless --cases says more. A second table
gives each method's RMSE per test actor, so a change that helps one actor and hurts another
shows.

The vendor rows fill takes from other labs and marker sets that no prior matches
(vendors/BTS.c3d: 52 % of its samples missing, the actor walks through the volume;
vendors/Vicon.c3d: an upper-body set), with extra gaps cut into their visible parts; the
data-driven fill has only the take's own partial frames there. They get three times the
cases, so each row has as many as the others.

    python benchmarks/accuracy.py [--cases N] [--methods linear spline ...] [--rows one,arms,...]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine import registry  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions, PriorTuning  # noqa: E402
from mocapfill_gui.engine.evaluation import (  # noqa: E402
    BODY_PARTS,
    cut_markers,
    cut_scattered,
    cut_segment,
    evaluate,
    labelled_only,
)

TAKES = REPO.parent / "shared" / "data" / "takes"
VENDORS = REPO.parent / "shared" / "data" / "vendors"
VENDOR_TAKES = {"BTS": "BTS.c3d", "Vicon": "Vicon.c3d"}
ACTORS = {"01_01.c3d": "01", "85_02.c3d": "85", "85_12.c3d": "85", "HDM_mm_01-02_03_120.c3d": "mm"}
TEST_TAKES = ["01_01.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
METHODS = list(registry.METHODS)[::-1]  # linear ... prior, auto
SINGLE = ("LWRA", "RKNE", "LFHD", "STRN", "RELB", "LANK", "C7", "RFIN")

# peers on these takes (3 cases per row): linear, spline, rigid, PCA
PEERS = {
    "one marker 1 s": (199.7, 156.4, 7.0, 68.5),
    "one marker 4 s": (442.2, 850.7, 12.0, 107.9),
    "both arms 2 s": (316.2, 426.3, 257.1, 332.8),
    "both arms 4 s": (418.5, 673.1, 249.8, 312.8),
    "left arm 4 s": (427.5, 999.1, 239.0, 257.8),
    "left leg 4 s": (453.5, 696.8, 252.0, 354.3),
    "head 4 s": (318.8, 485.6, 62.0, 119.0),
    "scattered": (153.6, 156.3, 37.5, 235.6),
}
UNFILLED_SHOWN = 0.0005  # a method leaving more of a row's samples unfilled says so (and is no peer on them)
PEER_METHODS = ("linear", "spline", "rigid")  # the first three of ``PEERS``, run by this repository too
WHOLE_PART_2S_PLUS = {r for r in PEERS if r.split()[0] in ("both", "left", "head") and not r.endswith(" 1 s")}


def rows() -> list[tuple[str, Callable]]:
    out = []
    for s in (0.25, 1, 2, 4):
        out.append(
            (
                f"one marker {s:g} s",
                lambda ctx, rng, s=s: cut_markers(ctx, (SINGLE[int(rng.integers(len(SINGLE)))],), s, rng),
            )
        )
    for part in ("left arm", "both arms", "left leg", "head"):
        for s in (1, 2, 4):
            out.append((f"{part} {s:g} s", lambda ctx, rng, p=part, s=s: cut_markers(ctx, BODY_PARTS[p], s, rng)))
    out.append(("scattered", lambda ctx, rng: cut_scattered(ctx, 0.08, 0.3, rng)))
    return out


def vendor_rows() -> list[tuple[str, str, Callable]]:
    """(row, vendor take, cut) for the takes no prior matches."""
    out: list[tuple[str, str, Callable]] = []
    for who in VENDOR_TAKES:
        out.append((f"{who} one marker 1 s", who, lambda ctx, rng: cut_segment(ctx, 1, 1.0, rng)))
        out.append((f"{who} segment 1 s", who, lambda ctx, rng: cut_segment(ctx, 3, 1.0, rng)))
        out.append((f"{who} scattered (8 %)", who, lambda ctx, rng: cut_scattered(ctx, 0.08, 0.3, rng)))
    return out


def body_part_args(description: str, default_rows: str) -> tuple[argparse.Namespace, list[str]]:
    """The command line of a benchmark on body-part rows (--rows "left leg 2 s,...", --cases, --seed)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--rows", default=default_rows)
    ap.add_argument("--cases", type=int, default=3, help="cases per test take per row")
    ap.add_argument("--seed", type=int, default=2011)
    args = ap.parse_args()
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    for r in rows:
        words = r.rsplit(" ", 2)
        if len(words) != 3 or words[0] not in BODY_PARTS or words[2] != "s" or not words[1].replace(".", "").isdigit():
            ap.error(f"{r!r} is not a body-part row (one of {', '.join(BODY_PARTS)} with 1/2/4 s)")
    return args, rows


def body_part_cases(row: str, cases: int, seed: int):
    """Yield (actor, prior paths, cut) for a body-part row: this benchmark's cases, same seed."""
    part, seconds = row.rsplit(" ", 2)[0], float(row.split()[-2])
    for ti, t in enumerate(TEST_TAKES):
        prior = [str(TAKES / n) for n in ACTORS if ACTORS[n] != ACTORS[t]]
        take = _take(str(TAKES / t))
        for case in range(cases):
            rng = np.random.default_rng([seed, ti, case, zlib.crc32(row.encode())])
            cut = cut_markers(take, BODY_PARTS[part], seconds, rng)
            if cut is not None:
                yield ACTORS[t], prior, cut


_TAKES: dict[str, FillContext] = {}


def _take(path: str) -> FillContext:
    if path not in _TAKES:
        _TAKES[path] = labelled_only(FillContext.from_take(load_take(path)))
    return _TAKES[path]


def _sources(args) -> list[tuple[str, Callable, list[tuple[str, str, list[str] | None]]]]:
    """Every selected row with its (actor, take file, prior paths) sources."""

    def wanted(n: str) -> bool:
        return not args.rows or any(s.strip() in n for s in args.rows.split(","))

    out = []
    for name, make in rows():
        if wanted(name):
            srcs = [
                (ACTORS[t], str(TAKES / t), [str(TAKES / n) for n in ACTORS if ACTORS[n] != ACTORS[t]])
                for t in TEST_TAKES
            ]
            out.append((name, make, srcs))
    if not args.no_vendors:
        for name, who, make in vendor_rows():
            if wanted(name):
                out.append((name, make, [(who, str(VENDORS / VENDOR_TAKES[who]), None)] * 3))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1, help="cases per test take per row (default 1: 3 per row)")
    ap.add_argument("--methods", nargs="+", default=METHODS, choices=METHODS)
    ap.add_argument("--rows", default="", help="comma-separated substrings selecting rows, e.g. 'arms,head'")
    ap.add_argument("--no-self-prior", action="store_true")
    ap.add_argument("--seed", type=int, default=2011)
    ap.add_argument("--k", type=int, default=None)
    ap.add_argument("--w-skeleton", type=float, default=None)
    ap.add_argument("--no-vendors", action="store_true", help="leave out the rows of the vendor takes")
    ap.add_argument(
        "--tuning", action="append", default=[], metavar="KEY=VALUE", help="a PriorTuning field, e.g. bones=false"
    )
    args = ap.parse_args()
    base = FillOptions()
    tuning = _tuning(ap, args.tuning)
    results: dict[str, dict[str, list[tuple[float, int, int, str]]]] = {}
    timing: dict[str, float] = {m: 0.0 for m in args.methods}
    for name, make, sources in _sources(args):
        results[name] = {m: [] for m in args.methods}
        for ti, (actor, path, prior) in enumerate(sources):
            for case in range(args.cases):
                rng = np.random.default_rng([args.seed, ti, case, zlib.crc32(name.encode())])
                cut = make(_take(path), rng)
                if cut is None:
                    continue
                for m in args.methods:
                    opts = FillOptions(
                        method=m,
                        prior=prior,
                        self_prior=not args.no_self_prior,
                        k=args.k or base.k,
                        w_skeleton=base.w_skeleton if args.w_skeleton is None else args.w_skeleton,
                        prior_tuning=tuning,
                    )
                    t0 = time.perf_counter()
                    s = evaluate(cut, opts)
                    timing[m] += time.perf_counter() - t0
                    results[name][m].append((s.rmse, s.filled, s.removed, actor))
        print(f"  done: {name}", file=sys.stderr, flush=True)
    print_table(results, args.methods)
    print()
    print_actors(results, args.methods)
    print("\ntotal fill time per method (s): " + ", ".join(f"{m} {t:.1f}" for m, t in timing.items()))
    return 0


def _tuning(ap: argparse.ArgumentParser, pairs: list[str]) -> PriorTuning:
    """PriorTuning with the given KEY=VALUE fields (bool, int, float or str, as the field is)."""
    tuning = PriorTuning()
    for pair in pairs:
        key, _, text = pair.partition("=")
        if key not in {f.name for f in dataclasses.fields(PriorTuning)}:
            ap.error(f"--tuning {pair!r}: PriorTuning has no field {key!r}")
        now = getattr(tuning, key)
        if isinstance(now, bool):
            if text.lower() not in ("true", "false"):
                ap.error(f"--tuning {pair!r}: {key} is true or false")
            value: object = text.lower() == "true"
        elif isinstance(now, (int, float, str)):
            try:
                value = type(now)(text)
            except ValueError:
                ap.error(f"--tuning {pair!r}: {key} is a {type(now).__name__}")
        else:
            ap.error(f"--tuning {pair!r}: {key} cannot be set from the command line")
        tuning = dataclasses.replace(tuning, **{key: value})
    return tuning


def _pooled(cases) -> tuple[float, float]:
    """RMSE pooled over the filled samples of all cases, and the unfilled fraction."""
    filled = sum(c[1] for c in cases)
    removed = sum(c[2] for c in cases)
    if not filled:
        return float("nan"), 1.0
    sq = sum((c[0] ** 2) * c[1] for c in cases if c[1])
    return float(np.sqrt(sq / filled)), 1 - filled / removed


def print_actors(results, methods) -> None:
    """RMSE per test actor (the spread a change must not widen), one cell per method."""
    actors = sorted({c[3] for per in results.values() for cases in per.values() for c in cases})
    print("per actor, RMSE (mm) as " + " / ".join(actors))
    head = ["scenario"] + methods
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, per in results.items():
        cells = [name]
        for m in methods:
            values = []
            for a in actors:
                mine = [c for c in per[m] if c[3] == a]
                values.append(f"{_pooled(mine)[0]:.0f}" if mine else "-")
            cells.append(" / ".join(values))
        print("| " + " | ".join(cells) + " |")


def best_peer(name: str, per) -> tuple[float | None, float | None]:
    """The best peer of a row as measured once (``PEERS``, 3 cases a row) and on this run's own
    cases: the peers this repository runs (linear, spline, rigid), where the run has them and they
    filled every case, beside PCA's measured figure. A target is judged on the run's own cases
    where it can be: 9 cases against a peer's 3 compares different gaps (one marker 4 s: rigid 12.0
    on its 3 cases, 16.9 on 9)."""
    peer = PEERS.get(name)
    if not peer:
        return None, None
    mine = []
    for i, m in enumerate(PEER_METHODS):
        if m in per:
            e, unfilled = _pooled(per[m])
            mine.append(e if unfilled <= UNFILLED_SHOWN and np.isfinite(e) else peer[i])
    here = min(mine + [peer[len(PEER_METHODS)]]) if len(mine) == len(PEER_METHODS) else None
    return min(peer), here


def print_table(results, methods) -> None:
    head = ["scenario"] + methods + ["best peer (3 cases)", "best peer (these cases)", "target"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, per in results.items():
        cells = [name]
        for m in methods:
            e, unf = _pooled(per[m])
            cells.append(f"{e:.1f}" + (f" ({100 * unf:.0f}% unfilled)" if unf > UNFILLED_SHOWN else ""))
        fixed, here = best_peer(name, per)
        cells.append(f"{fixed:.1f}" if fixed else "")
        cells.append(f"{here:.1f}" if here else "")
        best = here or fixed
        target = ""
        if best:
            parts = []
            if "auto" in per:
                parts.append("auto " + ("ok" if _pooled(per["auto"])[0] <= best else "MISSED"))
            if "prior" in per and name in WHOLE_PART_2S_PLUS:
                parts.append(
                    f"prior<{0.6 * best:.0f} " + ("ok" if _pooled(per["prior"])[0] <= 0.6 * best else "MISSED")
                )
            target = ", ".join(parts)
        cells.append(target)
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    sys.exit(main())
