"""Speed and memory of the prior fill against databases of 10k, 100k and 1M frames.

Big databases are made from the real takes of the actors *other* than the take being
filled (85_02, 85_12, HDM): each copy is the whole take rigidly rotated (random full 3-D
rotation) and shifted, scaled by a random factor in [0.9, 1.1] (another body size), with
0.5 mm noise, then normalised like any source take. Rotation and shift are taken out again
by the normalisation, so it is the scale and the noise that make the copies distinct poses.

Each size is built in its own subprocess (peak memory = that process's max RSS), then a
second subprocess loads it and fills:
  * both arms (LSHO LUPA LELB LFRM LWRA LWRB LFIN, L and R) cut for 2 s in 01_01, cold
    (index for that visible set built; Python imports warmed up first) and warm (index
    cached), and the cost against gap length;
  * a 60 s take (01_01 played forwards, backwards, forwards) with scattered gaps: 8 % of
    samples, lengths ~ exponential with mean 0.3 s.

    .venv/bin/python benchmarks/speed.py                 # 10k, 100k, 1M
    .venv/bin/python benchmarks/speed.py --no-1m         # skip the million-frame case
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
TAKES = REPO.parent / "shared" / "data" / "takes"
PRIOR_TAKES = ["85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
TARGET = "01_01.c3d"
ARMS = [s + m for s in "LR" for m in ("SHO", "UPA", "ELB", "FRM", "WRA", "WRB", "FIN")]


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def child_build(size: int, out: Path) -> dict:
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.prior.database import make_chunk, usable_labels
    from mocapfill_gui.engine.prior.normalise import find_root_cluster
    from mocapfill_gui.engine.prior.storage import append_chunk, create_database, write_manifest

    t0 = time.perf_counter()
    takes = [load_take(TAKES / f) for f in PRIOR_TAKES]
    labels = usable_labels(takes[0].positions, takes[0].canonical)
    cluster = find_root_cluster(takes[0].positions, takes[0].canonical)
    db = create_database(out, labels, cluster)
    rng = np.random.default_rng(size)
    total, i = 0, 0
    while total < size:
        t = takes[i % len(takes)]
        n = min(t.n_frames, size - total)
        pos = t.positions[:n]
        rot = _random_rotation(rng) if i >= len(takes) else np.eye(3)
        scale = rng.uniform(0.9, 1.1) if i >= len(takes) else 1.0
        world = scale * pos @ rot.T + rng.uniform(-5000, 5000, 3) + rng.normal(0, 0.5, pos.shape)
        chunk = make_chunk(
            world,
            t.canonical,
            t.rate,
            labels,
            cluster,
            units=t.units,
            name=f"{t.name}#{i}",
            source=str(t.path),
            sha256=f"synthetic-{size}-{i}",
        )
        append_chunk(db, chunk, write=False)
        total += n
        i += 1
    write_manifest(db)
    build_s = time.perf_counter() - t0
    size_b = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return {
        "frames": db.n_frames,
        "chunks": len(db.chunks),
        "build_s": build_s,
        "build_peak_mb": peak_mb(),
        "size_mb": size_b / 2**20,
    }


def _cut(ctx, idx, start, stop):
    from mocapfill_gui.engine.evaluation import cut_at

    c = cut_at(ctx, idx, start, stop)
    return c.ctx, c.gaps


def _scattered(ctx, rng):
    """Gaps on 8 % of the samples, exponential lengths with mean 0.3 s (as in the accuracy benchmark)."""
    from mocapfill_gui.engine.evaluation import cut_scattered

    c = cut_scattered(ctx, 0.08, 0.3, rng)
    return c.ctx, c.gaps


def child_fill(db_path: Path, scan: bool) -> dict:
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext, FillOptions
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.prior.neighbours import CACHE
    from mocapfill_gui.engine.prior.storage import load_database

    t0 = time.perf_counter()
    db = load_database(db_path)
    load_s = time.perf_counter() - t0
    ctx = FillContext.from_take(load_take(TAKES / TARGET))
    idx = [ctx.labels.index(m) for m in ARMS]
    opts = FillOptions(method="prior", prior=db)
    res: dict = {"load_s": load_s}

    def timed(c, gaps):
        t = time.perf_counter()
        out = fill_gaps(c, gaps, opts)
        assert all(hasattr(o, "values") for o in out), [
            getattr(o, "reason", "") for o in out if not hasattr(o, "values")
        ]
        return time.perf_counter() - t

    # warm-up without the database: imports and first-call costs are not the database's
    c, g = _cut(ctx, idx[:1], 100, 110)
    fill_gaps(c, g, FillOptions(method="prior", prior=None))
    c, g = _cut(ctx, idx, 1200, 1440)
    res["arms2_cold_s"] = timed(c, g)  # includes building the index for this visible set
    res["arms2_warm_s"] = timed(c, g)
    if scan:
        res["arms_by_length"] = {}
        for secs in (0.5, 1, 2, 4, 8):
            n = int(secs * ctx.rate)
            c, g = _cut(ctx, idx, 1000, 1000 + n)
            res["arms_by_length"][secs] = timed(c, g)
    CACHE.clear()
    long = np.concatenate([ctx.positions, ctx.positions[::-1], ctx.positions])[: int(60 * ctx.rate)]
    lctx = FillContext(long, ctx.labels, ctx.rate, "01_01x3")
    sc, sg = _scattered(lctx, np.random.default_rng(7))
    res["scattered_gaps"] = len(sg)
    res["scattered_s"] = timed(sc, sg)
    res["fill_peak_mb"] = peak_mb()
    return res


def _child(args: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise SystemExit(f"benchmark child {' '.join(args)} failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--no-1m", action="store_true", help="skip databases of a million frames or more")
    ap.add_argument("--workdir", type=Path, default=None, help="where to build the databases (default: a temp dir)")
    ap.add_argument("--child", choices=["build", "fill"], help=argparse.SUPPRESS)
    ap.add_argument("--db", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--size", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--scan", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child == "build":
        print(json.dumps(child_build(a.size, a.db)))
        return 0
    if a.child == "fill":
        print(json.dumps(child_fill(a.db, a.scan)))
        return 0
    sizes = [s for s in a.sizes if not (a.no_1m and s >= 1_000_000)]
    work = a.workdir or Path(tempfile.mkdtemp(prefix="mocapfill-speed-"))
    rows = []
    try:
        for i, size in enumerate(sizes):
            path = work / f"db_{size}"
            shutil.rmtree(path, ignore_errors=True)
            b = _child(["--child", "build", "--size", str(size), "--db", str(path)])
            os.sync()  # let the fresh files reach the disk, so the fill does not compete with write-back
            f = _child(["--child", "fill", "--db", str(path)] + (["--scan"] if i == len(sizes) - 1 else []))
            rows.append((size, b, f))
            shutil.rmtree(path, ignore_errors=True)
            print(f"  {size} frames done", file=sys.stderr, flush=True)
    finally:
        if a.workdir is None:
            shutil.rmtree(work, ignore_errors=True)
    head = (
        f"{'db frames':>10} {'build s':>8} {'build MB':>9} {'file MB':>8} {'load s':>7} "
        f"{'arms2s cold':>12} {'arms2s warm':>12} {'60s scattered':>14} {'fill MB':>8}"
    )
    print(head)
    print("-" * len(head))
    for _size, b, f in rows:
        print(
            f"{b['frames']:>10} {b['build_s']:>8.1f} {b['build_peak_mb']:>9.0f} {b['size_mb']:>8.0f} "
            f"{f['load_s']:>7.3f} "
            f"{f['arms2_cold_s']:>12.2f} {f['arms2_warm_s']:>12.2f} {f['scattered_s']:>14.2f} {f['fill_peak_mb']:>8.0f}"
        )
    print(
        "targets (1M): build < 60 s in < 2 GB; both arms 2 s < 1 s; "
        f"60 s scattered ({rows[-1][2]['scattered_gaps']} gaps) < 10 s"
    )
    if len(rows) > 1:
        (_, b0, f0), (_, b1, f1) = rows[0], rows[-1]
        ratio = b1["frames"] / b0["frames"]
        print(
            f"growth {b0['frames']} -> {b1['frames']} frames (x{ratio:.0f}): "
            f"build x{b1['build_s'] / b0['build_s']:.1f}, "
            f"arms cold x{f1['arms2_cold_s'] / f0['arms2_cold_s']:.1f}, "
            f"warm x{f1['arms2_warm_s'] / f0['arms2_warm_s']:.1f}, "
            f"scattered x{f1['scattered_s'] / f0['scattered_s']:.1f}"
        )
    scan = rows[-1][2].get("arms_by_length")
    if scan:
        print(
            f"both-arms gap length vs fill time at {rows[-1][1]['frames']} frames (index cached): "
            + ", ".join(f"{k} s: {v:.2f} s" for k, v in scan.items())
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
