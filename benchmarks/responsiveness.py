"""How fast the engine answers a technician: auto, the prior, Cancel, and the first candidate in the GUI.

Prints the table of the interactive targets (benchmarks/README.md, "Responsiveness"). The prior
for the real takes is the other actors' takes (as the GUI has it once a prior is chosen: read
once, indexes built on the first fill), Vicon.c3d has only its own frames. Engine times are
wall-clock seconds of ``fill_gaps`` in this process after the imports (the methods' code too:
the window imports it in the pool when a take opens); "cold" means the first fill of that take
and visible set. GUI numbers are recorded by tests/test_gui_fill_flow.py (run
here unless --no-gui); the command-line ratio compares two ``mocapfill fill`` runs, start-up
included.

    .venv/bin/python benchmarks/responsiveness.py            # everything (builds a 1M-frame database, ~1 min)
    .venv/bin/python benchmarks/responsiveness.py --no-1m --no-gui
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
DATA = REPO.parent / "shared" / "data"
TAKES = DATA / "takes"
PRIOR = [str(TAKES / n) for n in ("85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d")]
TIMINGS = REPO / "tests" / "artifacts" / "timings"
GUI_TEST = "tests/test_gui_fill_flow.py"


def _load():
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext
    from mocapfill_gui.engine.evaluation import labelled_only

    return labelled_only(FillContext.from_take(load_take(TAKES / "01_01.c3d")))


def _timed(ctx, gaps, options, cancel=None) -> tuple[float, list]:
    from mocapfill_gui.engine.dispatch import fill_gaps

    t = time.perf_counter()
    out = fill_gaps(ctx, gaps, options, cancel=cancel)
    return time.perf_counter() - t, out


def _filled(out) -> str:
    n = sum(1 for o in out if hasattr(o, "values"))
    chosen: dict[str, int] = {}
    for o in out:
        if hasattr(o, "values"):
            m = o.ref.chosen
            chosen[m] = chosen.get(m, 0) + 1
    return f"{n}/{len(out)} filled ({', '.join(f'{m} {k}' for m, k in sorted(chosen.items()))})"


def engine_rows() -> list[tuple[str, str, float, str]]:
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine import registry
    from mocapfill_gui.engine.api import FillContext, FillOptions
    from mocapfill_gui.engine.auto import helper_process
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at, cut_scattered
    from mocapfill_gui.engine.prior.resolve import resolve_prior

    rows = []
    ctx = _load()
    opts = FillOptions(method="auto", prior=PRIOR)
    resolve_prior(PRIOR, ctx, opts)  # the GUI reads the prior when it is chosen
    # the window imports the methods' code in the pool when a take opens (gui/fill_jobs.py), so
    # its first fill does not wait for it; a command-line fill does (the ratio row below)
    t = time.perf_counter()
    registry.load_all()
    loaded = time.perf_counter() - t
    rows.append(("the fill methods' code imported (the window: in the pool, on opening a take)", "", loaded, ""))
    one = cut_at(ctx, [ctx.labels.index("LWRA")], 1200, 1320)
    t, out = _timed(one.ctx, one.gaps, opts)
    rows.append(("auto, one single-marker 1 s gap (01_01 LWRA), engine time, cold", "<= 1 s", t, _filled(out)))
    t, out = _timed(one.ctx, one.gaps, opts)
    rows.append(("  the same gap again (indexes cached)", "", t, _filled(out)))
    arms = cut_at(ctx, [ctx.labels.index(m) for m in BODY_PARTS["both arms"]], 1200, 1440)
    t, out = _timed(arms.ctx, arms.gaps, opts)
    rows.append(("auto, a 2 s both-arms group (14 gaps, 01_01)", "<= 3 s", t, _filled(out)))
    vicon = load_take(DATA / "vendors" / "Vicon.c3d")
    vctx = FillContext.from_take(vicon)
    vgaps = find_gaps(vicon.positions).gaps
    t, out = _timed(vctx, vgaps, FillOptions(method="auto"))
    rows.append((f"auto, the {len(vgaps)} gaps of vendors/Vicon.c3d (own frames)", "<= 3 s", t, _filled(out)))
    long = np.concatenate([ctx.positions, ctx.positions[::-1], ctx.positions])[: int(60 * ctx.rate)]
    lctx = FillContext(long, ctx.labels, ctx.rate, "01_01x3")
    sc = cut_scattered(lctx, 0.08, 0.3, np.random.default_rng(7))
    resolve_prior(PRIOR, sc.ctx, opts)
    t, out = _timed(sc.ctx, sc.gaps, opts)
    rows.append((f"auto, a 60 s take with {len(sc.gaps)} scattered gaps", "<= 30 s", t, _filled(out)))
    # the same in one process, measured right after: this machine's speed drifts with its host, so
    # the helper's gain is read from the two together
    os.environ[helper_process.ENV_SWITCH] = "0"
    try:
        t, out = _timed(sc.ctx, sc.gaps, opts)
    finally:
        del os.environ[helper_process.ENV_SWITCH]
    rows.append(("  the same in one process (MOCAPFILL_AUTO_HELPER=0), indexes cached", "", t, _filled(out)))
    return rows


def cancel_rows(delays=(0.05, 0.3, 0.8, 1.5, 3.0, 6.0, 10.0)) -> tuple[str, str, float, str]:
    """Cancel an auto fill of the 60 s take at several moments; the worst time to stop."""
    from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import cut_scattered
    from mocapfill_gui.engine.prior.neighbours import CACHE

    ctx = _load()
    long = np.concatenate([ctx.positions, ctx.positions[::-1], ctx.positions])[: int(60 * ctx.rate)]
    sc = cut_scattered(FillContext(long, ctx.labels, ctx.rate, "01_01x3"), 0.08, 0.3, np.random.default_rng(11))
    stops = []
    for d in delays:
        CACHE.clear()
        flag = threading.Event()
        done: list[float] = []

        def run(flag=flag, done=done):
            try:
                fill_gaps(sc.ctx, sc.gaps, FillOptions(method="auto", prior=PRIOR), cancel=flag.is_set)
            except Cancelled:
                done.append(time.perf_counter())

        th = threading.Thread(target=run)
        th.start()
        time.sleep(d)
        asked = time.perf_counter()
        flag.set()
        th.join()
        if done:
            stops.append(done[0] - asked)
    worst = max(stops) if stops else float("nan")
    return (
        "time from Cancel to the engine stopped (auto, 60 s take)",
        "<= 0.3 s",
        worst,
        f"worst of {len(stops)} cancels at {', '.join(f'{d:g}' for d in delays)} s; median {np.median(stops):.3f} s",
    )


def million_rows(work: Path) -> list[tuple[str, str, float, str]]:
    from mocapfill_gui.engine.api import Cancelled, FillOptions
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at
    from mocapfill_gui.engine.prior.neighbours import CACHE
    from mocapfill_gui.engine.prior.storage import load_database

    path = work / "db_1m"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    build = [sys.executable, str(REPO / "benchmarks" / "speed.py"), "--child", "build", "--size", "1000000"]
    proc = subprocess.run([*build, "--db", str(path)], capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise SystemExit(f"building the 1M-frame database failed:\n{proc.stderr}")
    os.sync()
    db = load_database(path)
    ctx = _load()
    arms = cut_at(ctx, [ctx.labels.index(m) for m in BODY_PARTS["both arms"]], 1200, 1440)
    opts = FillOptions(method="prior", prior=db)
    warm_up = cut_at(ctx, [ctx.labels.index("LWRA")], 100, 110)
    fill_gaps(warm_up.ctx, warm_up.gaps, FillOptions(method="prior", prior=None))  # imports, first calls
    cold, out = _timed(arms.ctx, arms.gaps, opts)
    warm, _ = _timed(arms.ctx, arms.gaps, opts)
    # Cancel while the cold index is being built: the longest step that cannot check in between
    stops = []
    for d in (0.1, 0.3, 0.6):
        CACHE.clear()
        flag, done = threading.Event(), []

        def run(flag=flag, done=done):
            try:
                fill_gaps(arms.ctx, arms.gaps, opts, cancel=flag.is_set)
            except Cancelled:
                done.append(time.perf_counter())

        th = threading.Thread(target=run)
        th.start()
        time.sleep(d)
        asked = time.perf_counter()
        flag.set()
        th.join()
        if done:
            stops.append(done[0] - asked)
    return [
        (f"prior, 2 s both arms against {db.n_frames} database frames, cold", "<= 1 s", cold, _filled(out)),
        ("  warm (index for that visible set cached)", "<= 0.3 s", warm, ""),
        (
            "  time from Cancel to stopped, cancelled while building the 1M index",
            "<= 0.3 s",
            max(stops) if stops else float("nan"),
            f"{len(stops)} cancels",
        ),
    ]


def gui_rows(run: bool) -> list[tuple[str, str, float, str]]:
    files = {n: TIMINGS / f"{n}.json" for n in ("gui_fill_pending", "gui_auto_group")}
    if run:
        for p in files.values():
            p.unlink(missing_ok=True)
        subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", GUI_TEST], cwd=REPO)
    got = {n: json.loads(p.read_text()) if p.exists() else {} for n, p in files.items()}
    pending, group = got["gui_fill_pending"], got["gui_auto_group"]
    nan = float("nan")
    return [
        (
            'GUI: first candidate visible after "Fill all pending" (auto, Vicon.c3d)',
            "<= 1 s",
            pending.get("first_candidate_s", nan),
            "",
        ),
        ("GUI: Cancel to idle, session as before", "<= 0.3 s", pending.get("cancel_to_idle_s", nan), ""),
        (
            "GUI: longest wait between progress updates (auto, both arms)",
            "<= 0.5 s",
            group.get("longest_progress_gap_s", nan),
            f"{group.get('updates', 0)} updates in {group.get('total_s', nan):.1f} s",
        ),
    ]


def cli_ratio() -> tuple[str, str, float, str]:
    take = DATA / "vendors" / "Vicon.c3d"
    exe = str(Path(sys.executable).with_name("mocapfill"))
    out = Path(tempfile.mkdtemp(prefix="mocapfill-cli-"))
    times = {}
    try:
        for method in ("rigid", "auto"):
            t = time.perf_counter()
            p = subprocess.run(
                [exe, "fill", str(take), "-o", str(out / f"{method}.c3d"), "--method", method, "-q"],
                capture_output=True,
                text=True,
            )
            times[method] = time.perf_counter() - t
            if p.returncode != 0:
                raise SystemExit(f"mocapfill fill --method {method} failed:\n{p.stderr}")
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return (
        "CLI: mocapfill fill Vicon.c3d, --method auto / --method rigid (start-up included)",
        "ratio",
        times["auto"] / times["rigid"],
        f"auto {times['auto']:.2f} s, rigid {times['rigid']:.2f} s",
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-1m", action="store_true", help="skip the million-frame database")
    ap.add_argument("--no-gui", action="store_true", help="print the GUI numbers last recorded, do not run the test")
    a = ap.parse_args()
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    rows = engine_rows()
    rows.append(cancel_rows())
    if not a.no_1m:
        work = Path(tempfile.mkdtemp(prefix="mocapfill-resp-"))
        try:
            rows.extend(million_rows(work))
        finally:
            shutil.rmtree(work, ignore_errors=True)
    rows.extend(gui_rows(run=not a.no_gui))
    rows.append(cli_ratio())
    print(f"\nload average at the start: {load:.2f} (2 cores; numbers are indicative above ~0.5)\n")
    print("| case | target | measured | |\n|---|---|---|---|")
    missed = 0
    for name, target, value, note in rows:
        verdict = ""
        if target.startswith("<="):
            limit = float(target.split()[1])
            ok = value <= limit
            verdict = "ok" if ok else "MISSED"
            missed += not ok
        shown = f"{value:.2f}" if target == "ratio" else f"{value:.3f} s"
        print(f"| {name} | {target} | {shown} | {verdict} {note}".rstrip() + " |")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
