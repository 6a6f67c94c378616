"""Calibration benchmark: are the error ranges the user sees honest, for every method and kind of gap?

Leave-one-actor-out on the shared takes (the rows of benchmarks/accuracy.py: one marker
0.25-4 s, body parts 1-4 s, scattered): every method fills every case, and each fill's range
is stated by a table learned WITHOUT the fill's actor (engine/ranges/learn.py, which is itself
leave-one-actor-out inside). Printed per method and row kind: the share of true RMS errors
inside the stated 80 % interval (target 75-85 % in every cell, for lone gaps and groups as
units, and for the markers inside groups), the median ratio upper / lower (target <= 3), and
the share of true errors within 0.5-2x of the stated centre, beside the same share for the
method's own estimate. ``--write-table`` writes the table learned from every actor: the one
shipped with mocapfill (mocapfill_gui/engine/ranges/calibration.json).

    python benchmarks/calibration.py [--records FILE.jsonl] [--single N] [--part N] [--scattered N]
                                     [--methods auto,prior,...] [--rows one,arms,...] [--k 32]
                                     [--no-fill] [--write-table PATH]
    python benchmarks/calibration.py --estimates [--quick] [--methods ...] [--cases N] [--save OUT.json]
                                     [--load OUT.json]
        # the point estimate alone over k 4-64 and weights: within 0.5-2x, and whether it follows the local test
    python benchmarks/calibration.py --agreement   # what bounds it for short gaps (see agreement())
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import zlib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from accuracy import ACTORS, TAKES, TEST_TAKES, rows  # noqa: E402

from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill  # noqa: E402
from mocapfill_gui.engine.dispatch import fill_gaps  # noqa: E402
from mocapfill_gui.engine.evaluation import labelled_only  # noqa: E402
from mocapfill_gui.engine.registry import METHODS, method  # noqa: E402
from mocapfill_gui.review.fill_record import params_record  # noqa: E402

ROWS = ("one marker 1 s", "one marker 4 s", "left arm 2 s", "both arms 2 s", "left leg 2 s", "head 2 s", "scattered")
QUICK_ROWS = ("one marker 1 s", "both arms 2 s", "left leg 2 s", "scattered")
# (label, FillOptions fields): the k grid at the default weights, then weights at k = 8 and 32
GRID: list[tuple[str, dict]] = [(f"k={k}", {"k": k}) for k in (4, 8, 16, 32, 64)] + [
    ("k=8 smooth 10", {"k": 8, "w_smooth": 10.0}),
    ("k=8 smooth 100", {"k": 8, "w_smooth": 100.0}),
    ("k=32 smooth 10", {"k": 32, "w_smooth": 10.0}),
    ("k=32 smooth 1e4", {"k": 32, "w_smooth": 1e4}),
    ("k=32 pose 10", {"k": 32, "w_pose": 10.0}),
    ("k=32 motion 0", {"k": 32, "w_motion": 0.0}),
    ("k=32 skeleton 0", {"k": 32, "w_skeleton": 0.0}),
]
QUICK_GRID = ("k=4", "k=8", "k=32", "k=64", "k=8 smooth 10", "k=32 smooth 10", "k=32 pose 10")
AUTO_GRID = ("k=8", "k=32", "k=8 smooth 10")  # auto runs the prior 5x over: a smaller grid
ALL_METHODS = ("prior", "auto", "rigid", "spline", "pattern", "linear")
DEFAULT = "defaults"  # the one setting of the methods k and the weights do not reach
PARAM_KEYS = (
    "quality_spread",
    "quality_holdout",
    "holdout_frames",
    "chosen",
    "fit_scatter",
    "offset_drift",
    "tests",
)


def main() -> int:
    if "--estimates" in sys.argv[1:] or "--agreement" in sys.argv[1:]:
        sys.argv.remove("--estimates") if "--estimates" in sys.argv else None
        return estimates()
    from calibration_ranges import ranges_main

    return ranges_main()


def estimates() -> int:
    """The point estimate alone, per method, k and weights (before the ranges)."""
    ap = argparse.ArgumentParser(description="the point estimates' honesty over k and weights")
    ap.add_argument("--quick", action="store_true", help=f"rows {', '.join(QUICK_ROWS)} and 7 settings")
    ap.add_argument("--rows", default="", help="comma-separated substrings selecting rows")
    ap.add_argument("--methods", default=",".join(ALL_METHODS), help="comma-separated (default %(default)s)")
    ap.add_argument("--auto-grid", default=",".join(AUTO_GRID), help="settings auto runs (default %(default)s)")
    ap.add_argument("--cases", type=int, default=1, help="cases per test take per row (default 1)")
    ap.add_argument("--seed", type=int, default=2011)
    ap.add_argument("--save", help="write every gap's record (setting, row, true, estimate) to this JSON file")
    ap.add_argument("--load", help="print the tables of a JSON file written by --save (no fills)")
    ap.add_argument(
        "--agreement", action="store_true", help="only: how often the prior's two hold-out tests of a gap agree"
    )
    args = ap.parse_args()
    if args.agreement:
        return agreement(args.seed)
    if args.load:
        saved = json.loads(Path(args.load).read_text())
        records = [tuple(r) for r in saved["records"]]
        cpu = {(m, s): t for m, s, t in saved["cpu"]}
        plan = [(m, s, {}) for m, s in dict.fromkeys((r[0], r[1]) for r in records)]
        report(records, plan, list(dict.fromkeys(r[2] for r in records)), cpu)
        return 0
    wanted = QUICK_ROWS if args.quick else ROWS
    selected = [(n, f) for n, f in rows() if n in wanted]
    if args.rows:
        selected = [(n, f) for n, f in selected if any(s.strip() in n for s in args.rows.split(","))]
    grid = [(n, g) for n, g in GRID if not args.quick or n in QUICK_GRID]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in methods:
        method(m)  # an unknown name fails here, before the long run
    auto_grid = {s.strip() for s in args.auto_grid.split(",")}
    plan = []
    for m in methods:
        if not METHODS[m].uses_prior:
            plan.append((m, DEFAULT, {}))
        else:
            plan += [(m, n, g) for n, g in grid if m != "auto" or n in auto_grid]
    takes = {n: labelled_only(FillContext.from_take(load_take(TAKES / n))) for n in TEST_TAKES}
    records = []
    cpu: dict[tuple[str, str], float] = {}
    for name, make in selected:
        for ti, tname in enumerate(TEST_TAKES):
            prior = [str(TAKES / n) for n in ACTORS if ACTORS[n] != ACTORS[tname]]
            for case in range(args.cases):
                rng = np.random.default_rng([args.seed, ti, case, zlib.crc32(name.encode())])
                cut = make(takes[tname], rng)
                if cut is None:
                    continue
                to_mm = cut.ctx.to_mm
                for m, label, fields in plan:
                    opts = FillOptions(method=m, prior=prior, **fields)
                    t0 = time.process_time()
                    outs = fill_gaps(cut.ctx, cut.gaps, opts)
                    cpu[m, label] = cpu.get((m, label), 0.0) + time.process_time() - t0
                    for o in outs:
                        if not isinstance(o, GapFill) or o.quality is None:
                            continue
                        d = o.values - cut.truth[o.gap.start : o.gap.stop, o.gap.marker]
                        true = float(np.sqrt((d**2).sum(axis=1).mean())) * to_mm
                        flat = params_record(o)  # the fill's record as the autosave keeps it
                        extra = {k: _plain(flat[k]) for k in PARAM_KEYS if k in flat}
                        extra.update({k: v * to_mm for k, v in extra.items() if k.startswith("quality_")})
                        extra.update(marker=o.gap.marker, start=o.gap.start, case=case, take=tname)
                        records.append(
                            (m, label, name, ACTORS[tname], o.gap.frames, true, float(o.quality) * to_mm, extra)
                        )
        print(f"  done: {name}", file=sys.stderr, flush=True)
    if args.save:
        Path(args.save).write_text(json.dumps({"records": records, "cpu": [[m, s, t] for (m, s), t in cpu.items()]}))
    report(records, plan, [n for n, _ in selected], cpu)
    return 0


def agreement(seed: int) -> int:
    """What bounds an estimate measured near a short gap: the prior's test just before and its
    test just after the same gap (same settings, same length), filled separately, compared."""
    from mocapfill_gui.engine.prior import holdout
    from mocapfill_gui.engine.prior.fill import run_prior

    name, make = next((n, f) for n, f in rows() if n == "scattered")
    pairs = []
    for ti, tname in enumerate(TEST_TAKES):
        ctx = labelled_only(FillContext.from_take(load_take(TAKES / tname)))
        prior = [str(TAKES / n) for n in ACTORS if ACTORS[n] != ACTORS[tname]]
        cut = make(ctx, np.random.default_rng([seed, ti, 0, zlib.crc32(name.encode())]))
        opts = FillOptions(method="prior", prior=prior)
        quiet = lambda f, s: None  # noqa: E731
        got = [holdout.measure(cut.ctx, cut.gaps, opts, run_prior, quiet, bool, (side,)) for side in (-1, 1)]
        for g in cut.gaps:
            a, b = got[0].get(g), got[1].get(g)
            if a and b and a.frames == b.frames == g.frames:
                pairs.append((g.frames, a.error / max(b.error, 1e-12)))
        print(f"  done: {tname}", file=sys.stderr, flush=True)
    print("| gap length (frames) | gaps | the two tests within 2x of each other | log-sd of their ratio |")
    print("|---|---|---|---|")
    for lo, hi in ((1, 4), (4, 12), (12, 48), (48, 10**9), (1, 10**9)):
        r = np.array([x for n, x in pairs if lo <= n < hi])
        if r.size:
            words = "all" if (lo, hi) == (1, 10**9) else (f"{lo}-{hi - 1}" if hi < 10**9 else f">= {lo}")
            inside = np.mean((r >= 0.5) & (r <= 2))
            print(f"| {words} | {r.size} | {100 * inside:.0f} % | {np.std(np.log(r)):.2f} |")
    return 0


def _plain(v):
    return float(v) if isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) else v


def report(records, plan, row_names, cpu) -> None:
    """The tables: per method and setting, then per row, then the CPU seconds."""
    for name in dict.fromkeys(m for m, _, _ in plan):
        settings = [s for m, s, _ in plan if m == name]
        mine = [r[1:7] for r in records if r[0] == name]
        print(f"\n### {name}\n")
        print_table(mine, settings)
        print()
        print_rows(mine, settings, row_names)
    for name in dict.fromkeys(m for m, _, _ in plan):
        print_monotone(records, name, [s for m, s, _ in plan if m == name])
    print("\n| method | setting | fill CPU s |\n|---|---|---|")
    for (m, s), t in cpu.items():
        print(f"| {m} | {s} | {t:.1f} |")


def print_monotone(records, method, settings, base="k=32") -> None:
    """Does the estimate follow the local test? Per setting against ``base``, over the gaps filled
    in both: how many had their hold-out test error rise, and how many of those a lower estimate."""
    by = {}
    for m, s, _, _, _, _, e, x in records:
        if m == method and "quality_holdout" in x and "take" in x:
            by[s, x["take"], x["case"], x["marker"], x["start"]] = (x["quality_holdout"], e)
    if base not in settings or not by:
        return
    print(f"\n{method}: the estimate against the local (hold-out) test, each setting against {base}\n")
    print(
        "| setting | gaps in both | test worse | of those, estimate lower | median test ratio | median estimate ratio |"
    )
    print("|---|---|---|---|---|---|")
    for s in settings:
        if s == base:
            continue
        pairs = [(v, by[(base, *key[1:])]) for key, v in by.items() if key[0] == s and (base, *key[1:]) in by]
        if not pairs:
            continue
        worse = [(a, b) for a, b in pairs if a[0] > b[0]]
        lower = sum(1 for a, b in worse if a[1] < b[1])
        tr = np.median([a[0] / b[0] for a, b in pairs if b[0] > 0])
        er = np.median([a[1] / b[1] for a, b in pairs if b[1] > 0])
        print(f"| {s} | {len(pairs)} | {len(worse)} | {lower} | {tr:.2f} | {er:.2f} |")


def print_table(records, settings) -> None:
    print(
        "| setting | gaps | within 0.5-2x | too optimistic (true > 2x) | too cautious (true < 0.5x) "
        "| median true / estimate | median true (mm) | median estimate (mm) | target |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for s in settings:
        mine = [(t, e) for lab, _, _, _, t, e in records if lab == s and e > 0]
        if not mine:
            continue
        ratio = np.array([t / e for t, e in mine])
        inside = float(np.mean((ratio >= 0.5) & (ratio <= 2.0)))
        print(
            f"| {s} | {len(mine)} | {100 * inside:.0f} % | {100 * np.mean(ratio > 2):.0f} % | "
            f"{100 * np.mean(ratio < 0.5):.0f} % | {np.median(ratio):.2f} | {np.median([t for t, _ in mine]):.1f} | "
            f"{np.median([e for _, e in mine]):.1f} | {'ok' if inside >= 0.8 else 'MISSED'} |"
        )


def print_rows(records, settings, row_names) -> None:
    """Share of gaps within 0.5-2x, per row and setting (median true / estimate in brackets)."""
    print("| row | " + " | ".join(settings) + " |")
    print("|---|" + "---|" * len(settings))
    for row in row_names:
        cells = []
        for s in settings:
            ratio = np.array([t / e for lab, r, _, _, t, e in records if lab == s and r == row and e > 0])
            inside = np.mean((ratio >= 0.5) & (ratio <= 2.0)) if ratio.size else float("nan")
            cells.append(f"{100 * inside:.0f} % ({np.median(ratio):.2f})" if ratio.size else "")
        print(f"| {row} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    sys.exit(main())
