"""Throughput of ``mocapfill batch``: an archive of 40 takes with cut gaps, on 1 and 2 workers.

The archive is made from the shared takes (copies of the four full-body takes with 3-6 gaps of
0.2-1.5 s cut into each). Prints takes per minute with 1 and 2 local workers, the speed-up, the
peak memory of each worker process, and the time to resume a run killed half way (SIGKILL of the
whole batch, then a rerun of the same command).

    .venv/bin/python benchmarks/batch.py [--takes 40] [--method auto]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))
TAKES = REPO.parent / "shared" / "data" / "takes"
SOURCES = ["01_01.c3d", "85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
MARKERS = ["LWRA", "RKNE", "LFHD", "STRN", "RELB", "LANK", "C7", "RFIN", "LSHO", "RTOE"]


def make_archive(folder: Path, n: int) -> list[Path]:
    from helpers import write_with_gaps
    from mocapfill_gui.core.take import load_take

    takes = [load_take(TAKES / s) for s in SOURCES]
    rng = np.random.default_rng(14)
    out = []
    for i in range(n):
        t = takes[i % len(takes)]
        cuts = []
        for _ in range(int(rng.integers(3, 7))):
            m = t.canonical.index(MARKERS[int(rng.integers(len(MARKERS)))])
            length = int(rng.uniform(0.2, 1.5) * t.rate)
            start = int(rng.integers(t.rate, t.n_frames - length - t.rate))
            cuts.append((m, start, start + length))
        sub = folder / f"session{i // 10:02d}"
        sub.mkdir(parents=True, exist_ok=True)
        out.append(write_with_gaps(t, cuts, sub / f"{t.name}_{i:02d}.c3d"))
    return out


def run_library(archive: Path, out: Path, workers: int, method: str) -> dict:
    """One batch through the library, to read each worker's peak memory before the cluster closes."""
    import resource

    from mocapfill_gui.cli.batch_job import BatchSettings
    from mocapfill_gui.cli.batch_run import Cluster, discover, run_batch
    from mocapfill_gui.engine.api import FillOptions

    jobs = discover([archive], out)
    settings = BatchSettings(options=FillOptions(method=method))
    t0 = time.monotonic()
    cluster = Cluster(workers)
    started = time.monotonic() - t0
    try:
        t1 = time.monotonic()
        results = run_batch(jobs, out, settings, cluster, lambda r: None)
        seconds = time.monotonic() - t1
        peaks = cluster.client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    finally:
        cluster.close()
    failed = [r for r in results if r.status == "failed"]
    return {"workers": workers, "takes": len(results), "failed": len(failed), "seconds": seconds,
            "cluster_start_s": started, "per_min": 60 * len(results) / seconds,
            "peak_mb": sorted(peaks.values()), "gaps": sum(r.filled for r in results)}  # fmt: skip


def _done(out: Path) -> int:
    folder = out / ".mocapfill-batch" / "records"
    return (
        sum(json.loads(p.read_text()).get("state") == "done" for p in folder.glob("*.json")) if folder.is_dir() else 0
    )


def kill_and_resume(archive: Path, out: Path, workers: int, method: str, n: int) -> dict:
    cmd = [sys.executable, "-m", "mocapfill_gui.cli.main", "batch", str(archive), "-o", str(out), "--method", method,
           "--workers", str(workers)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    while _done(out) < n // 2 and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = _done(out)
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    resume = time.monotonic() - t0
    report = json.loads((out / "mocapfill-batch-report.json").read_text())["summary"]
    return {"killed_after": done, "resume_s": resume, "skipped": report["up_to_date"], "redone": report["filled"],
            "failed": report["failed"], "exit": p.returncode}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--takes", type=int, default=40)
    ap.add_argument("--method", default="auto")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="mocapfill-batch-bench-") as tmp:
        root = Path(tmp)
        make_archive(root / "archive", args.takes)
        rows = [run_library(root / "archive", root / f"out{w}", w, args.method) for w in (1, 2)]
        resume = kill_and_resume(root / "archive", root / "out-kill", 2, args.method, args.takes)
    print("| workers | takes | gaps filled | batch s | takes/min | peak MB per worker | failed |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        peaks = ", ".join(f"{m:.0f}" for m in r["peak_mb"])
        print(f"| {r['workers']} | {r['takes']} | {r['gaps']} | {r['seconds']:.1f} | {r['per_min']:.1f} | {peaks} | "
              f"{r['failed']} |")  # fmt: skip
    starts = f"{rows[0]['cluster_start_s']:.1f} / {rows[1]['cluster_start_s']:.1f} s"
    print(
        f"\nspeed-up 2 vs 1 worker: x{rows[1]['per_min'] / rows[0]['per_min']:.2f} "
        f"(cluster start {starts}, not counted)"
    )
    print(f"killed half way (after {resume['killed_after']} of {args.takes} takes), the rerun took "
          f"{resume['resume_s']:.1f} s: {resume['skipped']} up to date, {resume['redone']} filled, "
          f"{resume['failed']} failed (exit {resume['exit']})")  # fmt: skip
    print(f"method {args.method}, {os.cpu_count()} cores on this machine")
    return 0


if __name__ == "__main__":
    sys.exit(main())
