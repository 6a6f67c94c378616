"""The cases behind the error ranges: accuracy.py's rows cut into the shared takes, as records.

Leave-one-actor-out like accuracy.py: each test take's cases carry a prior made of the other
actors' takes. One marker rows get more cases than body parts (one gap a case against 4-14),
scattered ones fewer (hundreds of gaps a case). ``collect_to`` appends records to a JSON-lines
file as they come, so a long run that is stopped keeps what it measured and resumes.
"""

from __future__ import annotations

import sys
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from accuracy import ACTORS, TAKES, TEST_TAKES, rows  # noqa: E402

from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions  # noqa: E402
from mocapfill_gui.engine.evaluation import labelled_only  # noqa: E402
from mocapfill_gui.engine.ranges.collect import Case, RecordFile, records_of  # noqa: E402


def kind(row: str) -> str:
    """The row kind the targets are stated for: single marker, body part or scattered."""
    return "single" if row.startswith("one marker") else "scattered" if row == "scattered" else "part"


def cases(per_kind: dict[str, int], seed: int = 2011, wanted: list[str] | None = None) -> Iterator[Case]:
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


def collect_to(
    path: Path, per_kind: dict[str, int], methods: list[str], settings: dict[str, dict], wanted=None
) -> RecordFile:
    """Every case's records for every method and setting, appended to ``path`` (JSON lines; what
    is in it already is not measured again). The prior and auto run at each of ``settings``."""
    store = RecordFile(path)
    for case in cases(per_kind, wanted=wanted):
        for m in methods:
            for label, fields in settings.items() if m in ("prior", "auto") else [("defaults", {})]:
                if (case.name, m, label) not in store.done:
                    store.add(case, m, label, records_of(case, FillOptions(method=m, prior=list(case.prior), **fields)))
        print(f"  done: {case.name}", file=sys.stderr, flush=True)
    return store


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--single", type=int, default=8)
    ap.add_argument("--part", type=int, default=3)
    ap.add_argument("--scattered", type=int, default=2)
    ap.add_argument("--methods", default="linear,spline,pattern,rigid,prior,auto")
    ap.add_argument("--k", default="32")
    ap.add_argument("--rows", default="")
    a = ap.parse_args()
    settings = {f"k={k}": {"k": int(k)} for k in a.k.split(",")}
    wanted = [w.strip() for w in a.rows.split(",") if w.strip()] or None
    per = {"single": a.single, "part": a.part, "scattered": a.scattered}
    collect_to(Path(a.out), per, a.methods.split(","), settings, wanted)
