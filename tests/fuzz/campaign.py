"""Fault campaign: seeded hostile inputs against the guarded loader, the CLI and prior databases.

Every case must end in one of the expected outcomes — a clear error naming the file, or a load
(or a database open) — within the guard's bounds, never a traceback, a hang or an unbounded
parent; the input is never modified. The test suite runs a small campaign on every CI run
(tests/test_fuzz_campaign.py); run the full one here, it prints a table:

    .venv/bin/python tests/fuzz/campaign.py [--cases 200] [--cli] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
SOURCES = [DATA / "takes" / "85_02.c3d", DATA / "vendors" / "Vicon.c3d", DATA / "vendors" / "Qualisys.c3d",
           DATA / "vendors" / "C3DRotationExample.c3d", DATA / "vendors" / "Kistler.c3d"]  # fmt: skip

Mutation = Callable[[bytes, np.random.Generator], bytes]


def _param_span(data: bytes) -> tuple[int, int]:
    start = max(512, (data[0] - 1) * 512)
    return start, min(len(data), start + max(1, data[start + 2]) * 512)


def flip_header(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    for pos in rng.integers(0, 512, size=int(rng.integers(1, 9))):
        b[pos] = int(rng.integers(0, 256))
    return bytes(b)


def flip_parameters(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    lo, hi = _param_span(data)
    for pos in rng.integers(lo + 4, hi, size=int(rng.integers(1, 40))):
        b[pos] = int(rng.integers(0, 256))
    return bytes(b)


def flip_data(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    _, hi = _param_span(data)
    if hi < len(b):
        for pos in rng.integers(hi, len(b), size=int(rng.integers(1, 200))):
            b[pos] = int(rng.integers(0, 256))
    return bytes(b)


def truncate(data: bytes, rng: np.random.Generator) -> bytes:
    return data[: int(rng.integers(0, len(data)))]


def cut_on_a_frame(data: bytes, rng: np.random.Generator) -> bytes:
    """Cut where a frame ends and a 512-byte block ends too, as an interrupted copy leaves a file:
    the count the file states is then simply too high (it must be refused, not read short)."""
    points, analog = (int(v) for v in np.frombuffer(data[2:6], "<u2"))
    scale = float(np.frombuffer(data[12:16], "<f4")[0])
    offset = (int(np.frombuffer(data[16:18], "<u2")[0]) - 1) * 512
    frame = (4 * points + analog) * (4 if scale < 0 else 2)
    held = (len(data) - offset) // max(frame, 1)
    cuts = [offset + k * frame for k in range(1, held) if (offset + k * frame) % 512 == 0]
    return data[: cuts[int(rng.integers(len(cuts)))]] if cuts else truncate(data, rng)


def append_garbage(data: bytes, rng: np.random.Generator) -> bytes:
    return data + rng.integers(0, 256, size=int(rng.integers(1, 5000)), dtype=np.uint8).tobytes()


GENERATORS: dict[str, Mutation] = {
    "header bytes": flip_header,
    "parameter bytes": flip_parameters,
    "data bytes": flip_data,
    "truncation": truncate,
    "garbage appended": append_garbage,
    "cut on a frame": cut_on_a_frame,
}


def load_case(path: Path, timeout: float = 30.0) -> tuple[str, str, float]:
    """(outcome, detail, seconds): outcome is 'loaded', 'clear error' or 'BUG'."""
    from mocapfill_gui.core.errors import TakeError
    from mocapfill_gui.core.take import load_take

    t0 = time.monotonic()
    try:
        load_take(path, timeout=timeout)
    except TakeError as e:
        ok = str(path) in str(e) and "Traceback" not in str(e)
        return ("clear error" if ok else "BUG"), e.problem, time.monotonic() - t0
    except Exception as e:
        return "BUG", f"{type(e).__name__}: {e}", time.monotonic() - t0
    return "loaded", "", time.monotonic() - t0


def cli_case(path: Path, out: Path) -> tuple[str, str]:
    p = subprocess.run([sys.executable, "-m", "mocapfill_gui.cli.main", "fill", str(path), "-o", str(out),
                        "--method", "linear"], capture_output=True, text=True, timeout=120)  # fmt: skip
    if "Traceback" in p.stderr or p.returncode not in (0, 1):
        return "BUG", p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
    if p.returncode == 1 and out.exists():
        return "BUG", "failed but left an output"
    return ("written" if p.returncode == 0 else "clear error"), ""


def damage_manifest(meta: dict, rng: np.random.Generator) -> object:
    """One random structural damage of a manifest: a key dropped, a value of the wrong type, ..."""
    choice = int(rng.integers(6))
    m = json.loads(json.dumps(meta))
    if choice == 0:
        return [m] if rng.random() < 0.5 else None
    if choice == 1 and m:
        m.pop(list(m)[int(rng.integers(len(m)))])
    elif choice == 2 and m.get("chunks"):
        c = m["chunks"][int(rng.integers(len(m["chunks"])))]
        key = list(c)[int(rng.integers(len(c)))]
        c[key] = [None, "x", -1, 1e308, {}, True][int(rng.integers(6))]
    elif choice == 3:
        key = list(m)[int(rng.integers(len(m)))]
        m[key] = [None, "x", -1, [], {}][int(rng.integers(5))]
    elif choice == 4 and m.get("labels"):
        m["labels"] = m["labels"][: int(rng.integers(len(m["labels"])))]
    elif choice == 5 and m.get("chunks"):
        m["chunks"] = m["chunks"] * 2
    return m


def database_case(db: Path, work: Path, rng: np.random.Generator) -> tuple[str, str]:
    from mocapfill_gui.engine.prior.database import PriorError
    from mocapfill_gui.engine.prior.storage import load_database

    case = work / "db"
    shutil.rmtree(case, ignore_errors=True)
    shutil.copytree(db, case)
    meta = json.loads((case / "manifest.json").read_text())
    (case / "manifest.json").write_text(json.dumps(damage_manifest(meta, rng)))
    try:
        load_database(case)
    except PriorError as e:
        return ("clear error" if str(case) in str(e) else "BUG"), e.problem
    except Exception as e:
        return "BUG", f"{type(e).__name__}: {e}"
    return "loaded", ""


def run(cases: int, seed: int, cli: bool, work: Path, sources: list[Path] | None = None) -> dict:
    """Run the campaign; returns {'table': {(generator, outcome): count}, 'bugs': [...], ...}."""
    sources = [s for s in (sources or SOURCES) if s.is_file()]
    table: Counter = Counter()
    bugs: list[str] = []
    slowest = 0.0
    for i in range(cases):
        rng = np.random.default_rng([seed, i])
        src = sources[i % len(sources)]
        name = list(GENERATORS)[i % len(GENERATORS)]
        data = src.read_bytes()
        path = work / f"case{i}-{src.stem}.c3d"
        path.write_bytes(GENERATORS[name](data, rng))
        outcome, detail, secs = load_case(path)
        slowest = max(slowest, secs)
        if name == "cut on a frame" and outcome == "loaded" and path.stat().st_size % 512 == 0:
            outcome, detail = "BUG", f"read short without --accept-truncated ({path.stat().st_size} bytes)"
        table[(name, outcome)] += 1
        if outcome == "BUG":
            bugs.append(f"{name} #{i} of {src.name}: {detail}")
        if cli and outcome == "loaded":
            before = path.read_bytes()
            c_outcome, c_detail = cli_case(path, work / f"out{i}.c3d")
            table[(name + " (fill CLI)", c_outcome)] += 1
            if c_outcome == "BUG" or path.read_bytes() != before:
                bugs.append(f"{name} #{i} of {src.name}, fill: {c_detail or 'input modified'}")
        path.unlink()
    return {"table": table, "bugs": bugs, "slowest_s": slowest}


def run_databases(cases: int, seed: int, work: Path) -> dict:
    from mocapfill_gui.engine.prior.database import build_database
    from mocapfill_gui.engine.prior.storage import save_database

    db = save_database(build_database([SOURCES[0]]), work / "base-db").path
    table: Counter = Counter()
    bugs = []
    for i in range(cases):
        outcome, detail = database_case(db, work, np.random.default_rng([seed, 1000 + i]))
        table[("damaged manifest", outcome)] += 1
        if outcome == "BUG":
            bugs.append(f"manifest #{i}: {detail}")
    return {"table": table, "bugs": bugs}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cli", action="store_true", help="also fill every file that loads with the CLI")
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    with tempfile.TemporaryDirectory(prefix="mocapfill-fuzz-") as tmp:
        t0 = time.monotonic()
        files = run(args.cases, args.seed, args.cli, Path(tmp))
        dbs = run_databases(max(20, args.cases // 5), args.seed, Path(tmp))
        took = time.monotonic() - t0
    table = files["table"] + dbs["table"]
    outcomes = sorted({o for _, o in table})
    rows = sorted({g for g, _ in table})
    print("| generator | " + " | ".join(outcomes) + " |")
    print("|---|" + "---|" * len(outcomes))
    for g in rows:
        print(f"| {g} | " + " | ".join(str(table[(g, o)]) for o in outcomes) + " |")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"\n{sum(table.values())} cases in {took:.0f} s; slowest load {files['slowest_s']:.1f} s; "
          f"peak child memory {peak:.0f} MB")  # fmt: skip
    for b in files["bugs"] + dbs["bugs"]:
        print("BUG:", b)
    return 1 if files["bugs"] or dbs["bugs"] else 0


if __name__ == "__main__":
    sys.exit(main())
