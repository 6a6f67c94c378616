"""Load: ``mocapfill fill --method auto`` on long, wide and fast takes, time and peak memory.

A long take is a real take (01_01, with its real gaps plus scattered cut ones) repeated end to
end; a wide one repeats its markers side by side (labels ``LFHD``, ``LFHD_2``, ...; each copy
moved 2 m and started at another frame, so no two columns are equal), cut to the number of
markers asked for; a fast one is resampled to a higher rate. Each case runs the real command
line in a child process and reports its wall time and peak resident memory (the largest of the
command, its guarded reader and auto's second process, measured by the OS:
``getrusage(RUSAGE_CHILDREN)`` in a fresh process per case), and the time per 1,000 frames
against the first long case's (auto's cost should grow linearly with the frames).

    .venv/bin/python benchmarks/long_take.py           # 11k, 44k, 121k frames; 42, 150, 300 markers (~6 min quiet)
    .venv/bin/python benchmarks/long_take.py --frames 11000 --markers 300
    .venv/bin/python benchmarks/long_take.py --method rigid --frames 121000 --markers --fast
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))
BASE = REPO.parent / "shared" / "data" / "takes" / "01_01.c3d"
TARGET_GB = 2.0  # the target for auto on a 120k-frame take (benchmarks/README.md)


def base_positions(seed: int = 3) -> tuple[np.ndarray, list[str], float]:
    """01_01's labelled markers with its real gaps and 1% scattered gaps cut (mean 0.3 s)."""
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext
    from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only

    ctx = labelled_only(FillContext.from_take(load_take(BASE)))
    cut = cut_scattered(ctx, 0.01, 0.3, np.random.default_rng(seed))
    return cut.ctx.positions, list(ctx.labels), ctx.rate


def make_take(frames: int, markers: int | None = None, rate: float = 120.0) -> tuple[np.ndarray, list[str], float]:
    """``frames`` frames of 01_01 repeated end to end, its markers repeated side by side up to
    ``markers`` (None: its own), resampled to ``rate``."""
    pos, labels, base_rate = base_positions()
    widen = -(-markers // len(labels)) if markers else 1
    if rate != base_rate:  # resample each marker's seen stretches; gaps stay gaps
        t_old = np.arange(len(pos)) / base_rate
        t_new = np.arange(int(len(pos) * rate / base_rate)) / rate
        idx = np.minimum(np.searchsorted(t_old, t_new), len(pos) - 1)
        lo = np.maximum(idx - 1, 0)
        w = ((t_new - t_old[lo]) * base_rate).clip(0, 1)[:, None, None]
        pos = pos[lo] * (1 - w) + pos[idx] * w  # NaN where either neighbour is missing
    if widen > 1:
        cols, names = [pos], list(labels)
        for c in range(1, widen):
            cols.append(np.roll(pos, 97 * c, axis=0) + np.array([2000.0 * c, 0.0, 0.0]))
            names += [f"{lab}_{c + 1}" for lab in labels]
        pos, labels = np.concatenate(cols, axis=1)[:, :markers], names[:markers]
    reps = -(-frames // len(pos))
    return np.tile(pos, (reps, 1, 1))[:frames], labels, rate


PEAK_CHILD = """
import resource, subprocess, sys, time
t = time.perf_counter()
rc = subprocess.call(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
dt = time.perf_counter() - t
print(rc, dt, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def run_cli(take: Path, method: str, out: Path) -> tuple[int, float, float]:
    """(exit code, seconds, peak MB) of ``mocapfill fill``, measured from a fresh process."""
    cmd = [sys.executable, "-m", "mocapfill_gui.cli.main", "fill", str(take), "-o", str(out), "--method", method]
    cmd += ["--overwrite", "-q"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    line = subprocess.run([sys.executable, "-c", PEAK_CHILD, *cmd], capture_output=True, text=True, env=env, check=True)
    rc, dt, kb = line.stdout.split()
    return int(rc), float(dt), int(kb) / 1024  # ru_maxrss is in kilobytes on Linux


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", default="auto")
    ap.add_argument("--frames", type=int, nargs="*", default=[11000, 44000, 121000],
                    help="long cases, frames (whole copies of 01_01, rounded up)")  # fmt: skip
    ap.add_argument("--markers", type=int, nargs="*", default=[150, 300],
                    help="wide cases, markers (at 01_01's own length, beside a row of its own markers)")  # fmt: skip
    ap.add_argument("--fast", action="store_true", help="also the take resampled to 1000 Hz")
    args = ap.parse_args()
    base_pos, _, _ = base_positions()
    base = len(base_pos)
    cases = [(-(-f // base) * base, None, 120.0) for f in args.frames]
    if args.markers:
        cases += [(base, None, 120.0)] + [(base, m, 120.0) for m in args.markers]
    if args.fast:
        cases += [(base * 1000 // 120, None, 1000.0)]
    print(f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; mocapfill fill --method {args.method}")
    print(
        "| frames | markers | rate Hz | gaps | time s | s per 1k frames | vs first | peak RSS MB | MB per 10k frames |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    from helpers import write_points
    from mocapfill_gui.core.gaps import find_gaps

    first: float | None = None
    with tempfile.TemporaryDirectory() as tmp:
        for frames, markers, rate in cases:
            pos, labels, rate = make_take(frames, markers, rate)
            take = write_points(Path(tmp) / "long.c3d", pos, labels, rate)
            n_gaps = len(find_gaps(pos).gaps)
            rc, dt, mb = run_cli(take, args.method, Path(tmp) / "out.c3d")
            note = "" if rc == 0 else f" (exit {rc})"
            per_k = dt / len(pos) * 1000
            if first is None:
                first = per_k
            print(
                f"| {len(pos)} | {len(labels)} | {rate:g} | {n_gaps} | {dt:.1f}{note} | {per_k:.2f} "
                f"| {per_k / first:.2f}x | {mb:.0f} | {mb / len(pos) * 1e4:.0f} |",
                flush=True,
            )
    print(
        f"targets: auto on a 121k-frame take under {TARGET_GB:g} GB and within 1.3x the 11k take's time per "
        f"frame; 300 markers within 60 s on 2 free cores; load now {os.getloadavg()[0]:.1f} ({time.strftime('%H:%M')})"
    )


if __name__ == "__main__":
    main()
