"""The error ranges' benchmark (calibration.py's default): cases, records, tables.

The cases are accuracy.py's rows cut into the shared takes, leave-one-actor-out like
accuracy.py: each test take's cases carry a prior made of the other actors' takes. One marker
rows get more cases than body parts (one gap a case against 4-14), scattered ones fewer
(hundreds of gaps a case). ``collect_to`` appends records to a JSON-lines file as they come,
so a long run that is stopped keeps what it measured and resumes.
"""

from __future__ import annotations

import argparse
import sys
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from accuracy import ACTORS, TAKES, TEST_TAKES, VENDOR_TAKES, VENDORS, rows, vendor_rows  # noqa: E402

from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions  # noqa: E402
from mocapfill_gui.engine.evaluation import labelled_only  # noqa: E402
from mocapfill_gui.engine.ranges.collect import Case, RecordFile, records_of  # noqa: E402
from mocapfill_gui.engine.ranges.features import METHODS  # noqa: E402
from mocapfill_gui.engine.ranges.judge import Judged, Summary, judge_table, summarise  # noqa: E402
from mocapfill_gui.engine.ranges.learn import examples, learn_table  # noqa: E402


def kind(row: str) -> str:
    """The row kind the targets are stated for: single marker, body part or scattered (a vendor
    take's segment of three counts as a body part)."""
    return "single" if "one marker" in row else "scattered" if "scattered" in row else "part"


def cases(
    per_kind: dict[str, int], seed: int = 2011, wanted: list[str] | None = None, vendors: bool = True
) -> Iterator[Case]:
    """accuracy.py's rows on the shared takes, then (``vendors``) its rows on the vendor takes no
    prior matches: other labs and marker sets, each its own actor, with three times the cases
    (one take where the shared rows have three), filled from their own frames."""
    takes = {n: labelled_only(FillContext.from_take(load_take(TAKES / n))) for n in TEST_TAKES}
    for name, make in rows():
        if wanted and not any(w in name for w in wanted):
            continue
        for ti, tname in enumerate(TEST_TAKES):
            prior = tuple(str(TAKES / n) for n in ACTORS if ACTORS[n] != ACTORS[tname])
            for c in range(per_kind[kind(name)]):
                rng = np.random.default_rng([seed, ti, c, zlib.crc32(name.encode())])
                cut = make(takes[tname], rng)
                if cut is not None:
                    yield Case(cut, ACTORS[tname], name, f"{tname}/{name}/{c}", prior)
    if not vendors:
        return
    for name, who, make in vendor_rows():
        if wanted and not any(w in name for w in wanted):
            continue
        ctx = labelled_only(FillContext.from_take(load_take(VENDORS / VENDOR_TAKES[who])))
        for c in range(3 * per_kind[kind(name)]):
            rng = np.random.default_rng([seed, 0, c, zlib.crc32(name.encode())])
            cut = make(ctx, rng)
            if cut is not None and cut.gaps:
                yield Case(cut, who, name, f"{VENDOR_TAKES[who]}/{name}/{c}")


def collect_to(
    path: Path, per_kind: dict[str, int], methods: list[str], settings: dict[str, dict], wanted=None, vendors=True
) -> RecordFile:
    """Every case's records for every method and setting, appended to ``path`` (JSON lines; what
    is in it already is not measured again). The prior and auto run at each of ``settings``."""
    store = RecordFile(path)
    for case in cases(per_kind, wanted=wanted, vendors=vendors):
        for m in methods:
            for label, fields in settings.items() if m in ("prior", "auto") else [("defaults", {})]:
                if (case.name, m, label) not in store.done:
                    store.add(case, m, label, records_of(case, FillOptions(method=m, prior=list(case.prior), **fields)))
        print(f"  done: {case.name}", file=sys.stderr, flush=True)
    return store


KINDS = ("single", "part", "scattered")
KIND_WORDS = {"single": "single marker", "part": "body part", "scattered": "scattered"}
OUT = REPO / "benchmarks" / "out"


def judged_leave_one_actor_out(records) -> list[Judged]:
    """Every example's range from a table learned without its actor."""
    exs = examples(records)
    out: list[Judged] = []
    for a in sorted({r.actor for r, _ in records}):
        table = learn_table([x for x in records if x[0].actor != a])
        out += judge_table(table, [e for e in exs if e.actor == a])
    return out


def _cell(judged, method: str, kind_: str, levels: tuple[str, ...]) -> Summary | None:
    return summarise(
        judged,
        lambda j: (
            j.example.subject.method == method and kind(j.example.row) == kind_ and j.example.subject.level in levels
        ),
    )


def _own(judged, method: str, kind_: str, levels: tuple[str, ...]) -> float:
    """Share of true errors within 0.5-2x of the method's own estimate (the figure before ranges)."""
    r = [
        j.example.true / j.example.subject.estimate
        for j in judged
        if j.example.subject.method == method and kind(j.example.row) == kind_ and j.example.subject.level in levels
    ]
    return float(np.mean([(0.5 <= x <= 2.0) for x in r])) if r else float("nan")


Z80 = 1.2816  # the 90th percentile of a standard normal: an 80 % interval is +-Z80 sd


def _limit(judged, method: str, kind_: str, levels: tuple[str, ...]) -> str:
    """What the fill's own local tests allow: the median over the cell of exp(2 x Z80 x the log
    standard deviation of its tests), the upper / lower of an 80 % range for one more draw like
    them if their spread were known exactly (the real gap is one such draw at best). Fills with
    fewer than two tests (rigid, a prior body part) have none."""
    sds = [
        float(np.std(np.log(np.maximum(j.example.subject.tests, 1e-9)), ddof=1))
        for j in judged
        if j.example.subject.method == method
        and kind(j.example.row) == kind_
        and j.example.subject.level in levels
        and len(j.example.subject.tests) >= 2
    ]
    return f"{np.median(np.exp(2 * Z80 * np.array(sds))):.1f}" if len(sds) >= 10 else "-"


def report(judged: list[Judged], methods: list[str]) -> None:
    """The honesty table: per method and row kind, lone gaps and groups as units, then the
    markers inside groups."""
    print("\nLeave-one-actor-out: each fill's 80 % range from a table learned without its actor.")
    print("'units' are lone gaps and groups (a body part as one); 'markers' the markers inside groups.\n")
    print(
        "| method | row kind | units | inside 80 % range | median upper/lower (tests' own limit) | within 0.5-2x "
        "of centre (own estimate) | markers | inside | median upper/lower (limit) | within 0.5-2x (own) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for m in methods:
        for k in KINDS:
            u = _cell(judged, m, k, ("gap", "group"))
            g = _cell(judged, m, k, ("member",))
            if u is None and g is None:
                continue
            cells = [m, KIND_WORDS[k]]
            for s, levels in ((u, ("gap", "group")), (g, ("member",))):
                if s is None:
                    cells += ["0", "", "", ""]
                    continue
                mark = "" if 0.75 <= s.inside <= 0.85 else " ✗"
                own = _own(judged, m, k, levels)
                cells += [
                    str(s.n),
                    f"{100 * s.inside:.0f} %{mark}",
                    f"{s.ratio:.1f}{'' if s.ratio <= 3 else ' ✗'} ({_limit(judged, m, k, levels)})",
                    f"{100 * s.centred:.0f} % ({100 * own:.0f} %)",
                ]
            print("| " + " | ".join(cells) + " |")
    print("\nMisses by side (units): below the range = too cautious, above = too optimistic\n")
    print("| method | " + " | ".join(f"{KIND_WORDS[k]} below / above" for k in KINDS) + " |")
    print("|---|" + "---|" * len(KINDS))
    for m in methods:
        cells = []
        for k in KINDS:
            s = _cell(judged, m, k, ("gap", "group"))
            cells.append(f"{100 * s.low_miss:.0f} / {100 * s.high_miss:.0f} %" if s else "")
        print(f"| {m} | " + " | ".join(cells) + " |")


def report_settings(judged: list[Judged], methods: list[str]) -> None:
    """Per k (the prior and auto): does the range stay honest when k changes?"""
    settings = sorted({j.example.key[1] for j in judged if j.example.subject.method in ("prior", "auto")})
    if len(settings) < 2:
        return
    print("\nPer setting (every row kind together)\n")
    print("| method | setting | units | inside | median upper/lower | markers | inside | median upper/lower |")
    print("|---|---|---|---|---|---|---|---|")
    for m in (x for x in methods if x in ("prior", "auto")):
        for st in settings:
            cells = [m, st]
            for levels in (("gap", "group"), ("member",)):
                s = summarise(
                    judged,
                    lambda j, lv=levels, st=st, m=m: (
                        j.example.subject.method == m and j.example.key[1] == st and j.example.subject.level in lv
                    ),
                )
                cells += [str(s.n), f"{100 * s.inside:.0f} %", f"{s.ratio:.1f}"] if s else ["0", "", ""]
            print("| " + " | ".join(cells) + " |")


def ranges_main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", default=str(OUT / "calibration-records.jsonl"), help="JSON lines (resumed)")
    ap.add_argument("--single", type=int, default=8, help="cases per test take per one-marker row (default 8)")
    ap.add_argument("--part", type=int, default=3, help="cases per test take per body-part row (default 3)")
    ap.add_argument("--scattered", type=int, default=2, help="cases per test take of the scattered row (default 2)")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated (default %(default)s)")
    ap.add_argument("--rows", default="", help="comma-separated substrings selecting rows")
    ap.add_argument(
        "--k",
        default="32",
        help="k of the prior and auto (comma-separated, default 32; --no-fill: the records read)",
    )
    ap.add_argument("--no-fill", action="store_true", help="only the tables of the records already measured")
    ap.add_argument("--no-vendors", action="store_true", help="leave out the vendor takes' rows")
    ap.add_argument("--write-table", metavar="PATH", help="write the table learned from every actor here")
    args = ap.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    path = Path(args.records)
    path.parent.mkdir(parents=True, exist_ok=True)
    settings = {f"k={k}": {"k": int(k)} for k in args.k.split(",")}
    if args.no_fill:
        store = RecordFile(path)
    else:
        wanted = [w.strip() for w in args.rows.split(",") if w.strip()] or None
        per = {"single": args.single, "part": args.part, "scattered": args.scattered}
        store = collect_to(path, per, methods, settings, wanted, not args.no_vendors)
    # the settings asked for only (the classic methods' one setting always): a table and its
    # judging rest on the same records, whatever else the file holds from other runs
    records = [(r, s) for r, s in store.records if r.facts.method in methods and (s in settings or s == "defaults")]
    if not records:
        print(f"no records in {path}", file=sys.stderr)
        return 1
    judged = judged_leave_one_actor_out(records)
    report(judged, methods)
    report_settings(judged, methods)
    if args.write_table:
        table = learn_table(
            records,
            about={
                "takes": sorted({r.case.split("/")[0] for r, _ in records}),
                "by": "benchmarks/calibration.py (accuracy.py's rows, leave-one-actor-out)",
            },
        )
        table.save(args.write_table)
        print(f"\nwrote {args.write_table} ({len(table.models)} models, {len(records)} records)")
    return 0


if __name__ == "__main__":
    sys.exit(ranges_main())
