"""Start-up time of the command line and of the engine's import, median of several runs.

Every ``mocapfill`` run pays its start-up before argparse has even looked at the command line,
so ``--help`` and a usage error must not import the fill methods (numpy, scipy, the prior's
index). Each row starts a fresh interpreter; the first run of each row is a warm-up (file
cache) and not counted. Run it on a quiet machine:

    .venv/bin/python benchmarks/startup.py [--runs 9] [--take ../shared/data/takes/85_02.c3d]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TAKE = REPO.parent / "shared" / "data" / "takes" / "85_02.c3d"


def rows(take: Path) -> list[tuple[str, list[str]]]:
    exe = Path(sys.executable)
    cli = (
        [str(exe.with_name("mocapfill"))]
        if exe.with_name("mocapfill").is_file()
        else [str(exe), "-m", "mocapfill_gui.cli.main"]
    )
    return [
        ("python -c pass (the interpreter alone)", [str(exe), "-c", "pass"]),
        ("mocapfill --help", [*cli, "--help"]),
        ("mocapfill --version", [*cli, "--version"]),
        ("mocapfill fill --help", [*cli, "fill", "--help"]),
        ("mocapfill gaps (a usage error: no file)", [*cli, "gaps"]),
        (f"mocapfill gaps {take.name} (start to exit)", [*cli, "gaps", str(take)]),
        ("python -c 'import mocapfill_gui.engine'", [str(exe), "-c", "import mocapfill_gui.engine"]),
        ("python -c 'import mocapfill_gui.engine.registry'", [str(exe), "-c", "import mocapfill_gui.engine.registry"]),
    ]


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=REPO, check=False)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=7, help="timed runs per row (default 7), after one warm-up")
    p.add_argument("--take", type=Path, default=TAKE, help=f"take for the gaps row (default {TAKE.name})")
    args = p.parse_args(argv)
    print(f"| command | median (s) | min (s) | max (s) |  ({args.runs} runs each)\n|---|---|---|---|")
    for what, cmd in rows(args.take):
        if "gaps" in what and "start to exit" in what and not args.take.is_file():
            print(f"| {what} | (no such take: {args.take}) | | |")
            continue
        timed(cmd)
        times = [timed(cmd) for _ in range(args.runs)]
        print(f"| {what} | {statistics.median(times):.3f} | {min(times):.3f} | {max(times):.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
