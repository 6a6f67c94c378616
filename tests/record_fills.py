"""Fills recorded to the bit: the guard that proves a refactor changed nothing a user gets.

Gaps are cut into the shared takes (and Vicon.c3d keeps its real ones); every method fills
them as the CLI would, and each outcome is reduced to a fingerprint: the method name, the
quality estimate, the donors, the reason of a refusal, and sha256 hashes of the values, the
per-frame cost and the neighbour trace (float64/int32 bytes). ``tests/recorded_fills.json``
holds the fingerprints recorded from the code before a refactor; ``test_recorded_fills.py``
compares today's against them, value for value.

A deliberate change of behaviour re-records them (and says so in its commit)::

    .venv/bin/python -m tests.record_fills            # rewrite tests/recorded_fills.json
    .venv/bin/python -m tests.record_fills --check    # compare only, print what differs
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
RECORDED = REPO / "tests" / "recorded_fills.json"
METHODS = ("auto", "prior", "rigid", "pattern", "spline", "linear")
ARM = ["ELB", "FRM", "WRA", "WRB", "FIN"]
HASH_CHARS = 20  # 80 bits of sha256: a changed sample still changes the hash, the file stays small


@dataclass(frozen=True)
class Case:
    """A take, the gaps cut into it (labels, start, stop; 0-based, stop exclusive) and the prior
    takes (other actors) ``auto`` and ``prior`` use beside the take's own frames."""

    file: str
    cuts: tuple[tuple[tuple[str, ...], int, int], ...]
    prior: tuple[str, ...] = ()


CASES = {
    "01_01": Case(
        "takes/01_01.c3d",
        (
            (("LWRA",), 600, 720),  # 1 s, one marker
            (tuple("R" + m for m in ARM), 1500, 1560),  # a whole arm, 0.5 s
            (("LTOE",), 0, 48),  # at the take's start: one border only
            (("RFHD",), 2000, 2012),
        ),
        ("takes/85_02.c3d", "takes/85_12.c3d", "takes/HDM_mm_01-02_03_120.c3d"),
    ),
    "85_02": Case(
        "takes/85_02.c3d",
        (
            (("LKNE",), 300, 420),
            (tuple("L" + m for m in ARM), 500, 560),
            (("RFIN",), 760, 810),  # at the take's end
        ),
        ("takes/01_01.c3d", "takes/HDM_mm_01-02_03_120.c3d"),
    ),
    "HDM_mm": Case(
        "takes/HDM_mm_01-02_03_120.c3d",
        (
            (("RWRA",), 1000, 1240),  # 2 s
            (("LKNE", "LSHN", "LANK"), 2000, 2060),
            (("C7",), 3000, 3010),
        ),
        ("takes/01_01.c3d", "takes/85_02.c3d", "takes/85_12.c3d"),
    ),
    "Vicon": Case("vendors/Vicon.c3d", ()),  # its own 34 real gaps, two subjects; no CMU-labelled prior fits
}


def available() -> str | None:
    """Why the recording cannot run here (the shared data is missing), or None."""
    missing = sorted({f for c in CASES.values() for f in (c.file, *c.prior) if not (DATA / f).is_file()})
    return f"real data not found: {', '.join(missing)} under {DATA}" if missing else None


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:HASH_CHARS]


def _number(x: Any) -> float | None:
    return None if x is None else float(x)


def fingerprint(outcome: Any) -> dict[str, Any]:
    """What of one outcome must not change: exact numbers, hashes of exact arrays, the words shown."""
    from mocapfill_gui.engine.api import GapFill

    g = outcome.gap
    out: dict[str, Any] = {"gap": [g.marker, g.start, g.stop], "method": str(outcome.method)}
    if not isinstance(outcome, GapFill):
        out["reason"] = outcome.reason
        return out
    out["values"] = _digest(np.asarray(outcome.values, dtype=np.float64))
    out["quality"] = _number(outcome.quality)
    out["donors"] = list(outcome.donors)
    if outcome.frame_cost is not None:
        out["frame_cost"] = _digest(np.asarray(outcome.frame_cost, dtype=np.float64))
    t = outcome.neighbours
    if t is not None:
        out["neighbours"] = _digest(np.asarray([t.start]), t.take_index, t.frame, t.weight)
        out["sources"] = [Path(s).name for s in t.sources]
    return out


def _cut(ctx: Any, cuts: tuple[tuple[tuple[str, ...], int, int], ...]) -> Any:
    from dataclasses import replace

    pos = ctx.positions.copy()
    for labels, start, stop in cuts:
        pos[start:stop, [ctx.labels.index(lab) for lab in labels]] = np.nan
    return replace(ctx, positions=pos)


@cache
def cut_take(name: str) -> tuple[Any, list[Any]]:
    """The case's take as the engine sees it, with its gaps cut, and every gap in it (real ones too)."""
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext

    case = CASES[name]
    ctx = _cut(FillContext.from_take(load_take(DATA / case.file)), case.cuts)
    return ctx, find_gaps(ctx.positions).gaps


def fill(name: str, method: str) -> list[dict[str, Any]]:
    """One fingerprint per gap of case ``name`` filled with ``method``, as ``mocapfill fill`` asks it."""
    from mocapfill_gui.engine.api import FillOptions
    from mocapfill_gui.engine.dispatch import fill_gaps

    ctx, gaps = cut_take(name)
    prior = [str(DATA / p) for p in CASES[name].prior] or None
    options = FillOptions(method=method, prior=prior, neighbour_poses=False)
    return [fingerprint(o) for o in fill_gaps(ctx, gaps, options)]


def key(name: str, method: str) -> str:
    return f"{name}/{method}"


def record() -> dict[str, list[dict[str, Any]]]:
    return {key(name, m): fill(name, m) for name in CASES for m in METHODS}


def differences(want: dict[str, Any], got: dict[str, Any]) -> list[str]:
    """Each fingerprint field that differs, in words (empty when identical)."""
    lines = [f"{k}: missing" for k in want if k not in got] + [f"{k}: new" for k in got if k not in want]
    for key in want.keys() & got.keys():
        a, b = want[key], got[key]
        if len(a) != len(b):
            lines.append(f"{key}: {len(a)} outcomes recorded, {len(b)} now")
            continue
        for x, y in zip(a, b):
            for field in sorted(x.keys() | y.keys()):
                if x.get(field) != y.get(field):
                    lines.append(f"{key} gap {x['gap']}: {field} {x.get(field)!r} -> {y.get(field)!r}")
    return sorted(lines)


def dumps(fills: dict[str, list[dict[str, Any]]]) -> str:
    """JSON with one outcome a line, so a re-recording's diff shows which gaps changed."""
    blocks = [
        f"{json.dumps(key)}: [\n" + ",\n".join(json.dumps(o, separators=(",", ":")) for o in prints) + "\n]"
        for key, prints in fills.items()
    ]
    return "{\n" + ",\n".join(blocks) + "\n}\n"


def load_recorded() -> dict[str, Any]:
    return json.loads(RECORDED.read_text())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.record_fills", description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="compare with the recording instead of rewriting it")
    args = p.parse_args(argv)
    why = available()
    if why:
        print(why, file=sys.stderr)
        return 1
    got = record()
    if args.check:
        diff = differences(load_recorded(), got)
        print("\n".join(diff) or "identical to the recording")
        return 1 if diff else 0
    RECORDED.write_text(dumps(got))
    n = sum(len(v) for v in got.values())
    print(f"recorded {n} outcomes of {len(got)} fills in {RECORDED.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
