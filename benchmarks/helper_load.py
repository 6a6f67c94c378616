"""Does auto's second process pay on a busy machine? ``mocapfill fill`` with and without it.

Auto uses a helper process for its classic jobs (engine/auto/helper_process.py) when a core is
free. This runs the real command line on one take, alternating with the helper and without it
(``MOCAPFILL_AUTO_HELPER=0``), each in a fresh process so no run finds another's caches, and
prints each run's wall time beside the machine's load (1-minute load average, and the share of
the CPUs busy over the run, from psutil) and whether the helper counted as wanted then.

    .venv/bin/python benchmarks/helper_load.py                # 3 pairs on 01_01 x 2 (5,502 frames)
    .venv/bin/python benchmarks/helper_load.py --pairs 5 --copies 1
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))


def run(take: Path, out: Path, helper: bool) -> tuple[float, float, float]:
    """(seconds, load average before, mean CPU busy % over the run) of one fill."""
    env = dict(os.environ, PYTHONPATH=str(REPO), MOCAPFILL_AUTO_HELPER="1" if helper else "0")
    cmd = [sys.executable, "-m", "mocapfill_gui.cli.main", "fill", str(take), "-o", str(out), "--overwrite", "-q"]
    load = os.getloadavg()[0]
    psutil.cpu_percent()  # starts the interval
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t, load, psutil.cpu_percent()


def main() -> None:
    from long_take import base_positions, make_take, write_take

    from mocapfill_gui.engine.auto import helper_process

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--copies", type=int, default=2, help="length in copies of 01_01 (2,751 frames each)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        pos, labels, rate = make_take(args.copies * len(base_positions()[0]))
        take = write_take(Path(tmp) / "take.c3d", pos, labels, rate)
        print(f"{len(pos)} frames, {len(labels)} markers, {os.cpu_count()} CPUs")
        print("| pair | helper | wanted by the rule | load before | CPU busy % | time s |")
        print("|---|---|---|---|---|---|")
        for pair in range(args.pairs):
            order = (True, False) if pair % 2 == 0 else (False, True)
            for helper in order:
                wanted = helper_process.wanted(100)
                dt, load, busy = run(take, Path(tmp) / "out.c3d", helper)
                print(f"| {pair + 1} | {'yes' if helper else 'no'} | {wanted} | {load:.1f} | {busy:.0f} | {dt:.1f} |",
                      flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
