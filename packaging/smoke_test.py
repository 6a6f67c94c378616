"""Build the standalone application and check it unattended, as a technician's first start would.

    python packaging/smoke_test.py [--no-build]

Under a virtual display (xvfb-run, when there is no DISPLAY) the bundle runs its own
``--self-test``: opens the demo, opens a take (a real take with gaps cut into it when
../shared/data is there, else the demo's), fills it with every method, exports and reads the
result back; and auto, given the bundle as its second process, fills as it does alone. Every
run has a time-out, and the bundle runs with MOCAPFILL_FAIL_ON_DIALOG, so a message box fails
the check (exit 3) instead of hanging it. Also checked: a dialog really ends the bundle, and
``--install-desktop`` writes an entry that starts this bundle. Exit 0 when all
passed; a table of the numbers (build time, size, start-up) either way.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
from build import build, executable, folder_bytes  # noqa: E402

SELF_TEST_TIMEOUT_S = 600
DIALOG_TIMEOUT_S = 120
CUTS = [("LFHD", 100, 130), ("RKNE", 300, 340), ("LWRA", 500, 560)]


def run(cmd: list[str], env: dict[str, str], timeout: float) -> tuple[int | None, str, str, float]:
    """(exit code or None on time-out, stdout, stderr, seconds); a hung run is killed with its children."""
    display = (
        []
        if os.environ.get("DISPLAY") or sys.platform != "linux"
        else ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24"]
    )
    t0 = time.monotonic()
    p = subprocess.Popen(
        [*display, *cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    try:
        out, err = p.communicate(timeout=timeout)
        return p.returncode, out, err, time.monotonic() - t0
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        return None, out, err, time.monotonic() - t0


def take_with_gaps(folder: Path) -> Path | None:
    src = REPO.parent / "shared" / "data" / "takes" / "85_02.c3d"
    if not src.is_file():
        return None
    sys.path.insert(0, str(REPO / "tests"))
    from helpers import write_with_gaps
    from mocapfill_gui.core.take import load_take

    real = load_take(src)
    return write_with_gaps(real, [(real.canonical.index(m), a, b) for m, a, b in CUTS], folder / "85_02 with gaps.c3d")


def helper_check(exe: Path, take: Path) -> tuple[str, str]:
    """The bundle as auto's second process (``engine/auto/helper_process``): the same fills as one process.

    Returns (table row, failure or "")."""
    import numpy as np

    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext, FillOptions
    from mocapfill_gui.engine.auto import helper_process, helper_protocol, schedule
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only

    # many short gaps, so the helper is ready while work is left for it (a few gaps are done first here)
    cut = cut_scattered(labelled_only(FillContext.from_take(load_take(take))), 0.03, 0.3, np.random.default_rng(5))
    ctx, gaps = cut.ctx, cut.gaps
    os.environ[helper_process.ENV_SWITCH] = "0"
    alone = fill_gaps(ctx, gaps, FillOptions(method="auto"))
    del os.environ[helper_process.ENV_SWITCH]
    made: list[helper_process.Helper] = []
    real_helper, real_min = helper_process.Helper, helper_process.MIN_GAPS

    def recording(*a, **k):
        made.append(real_helper(*a, **k))
        return made[-1]

    helper_process.command = lambda: [str(exe), helper_protocol.FLAG]
    helper_process.Helper, helper_process.MIN_GAPS = recording, 1  # type: ignore[misc]
    # every classic job after the first batch is left to the helper, however slowly it starts
    real_take = schedule._Shared.take
    schedule._Shared.take = lambda self, wait=False: real_take(self, wait) if wait else None  # type: ignore
    try:
        helped = fill_gaps(ctx, gaps, FillOptions(method="auto"))
    finally:
        helper_process.Helper, helper_process.MIN_GAPS = real_helper, real_min  # type: ignore[misc]
        schedule._Shared.take = real_take  # type: ignore[method-assign]
    jobs = sum(h.jobs_done for h in made)
    same = [o.method for o in alone] == [o.method for o in helped] and all(
        np.array_equal(getattr(a, "values", None), getattr(b, "values", None)) for a, b in zip(alone, helped)
    )
    row = f"{jobs} classic jobs in the bundle's helper process, fills {'identical' if same else 'DIFFERENT'}"
    return row, "" if jobs and same else f"auto with the bundle as its second process: {row}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--no-build", action="store_true", help="check the bundle already in packaging/dist")
    a = p.parse_args(argv)
    dist = HERE / "dist"
    info = build(dist) if not a.no_build else json.loads((dist / "build-info.json").read_text())
    exe = executable(dist)
    failures: list[str] = []
    rows = [
        ("bundle size", f"{folder_bytes(dist / 'mocapfill') / 2**20:.0f} MB"),
        ("build time", f"{info['build_s']:.0f} s"),
    ]
    with tempfile.TemporaryDirectory(prefix="mocapfill-smoke-") as tmp_name:
        tmp = Path(tmp_name)
        env = dict(os.environ, MOCAPFILL_FAIL_ON_DIALOG="1", XDG_DATA_HOME=str(tmp / "xdg"))
        for var in ("MOCAPFILL_CONFIG_DIR", "MOCAPFILL_DATA_DIR", "MOCAPFILL_CACHE_DIR", "MOCAPFILL_LOG_DIR"):
            env[var] = str(tmp / var.split("_")[1].lower())
        env.pop("PYTHONPATH", None)  # the bundle must need nothing from this environment

        take = take_with_gaps(tmp)
        code, out, err, secs = run(
            [str(exe), "--self-test", str(tmp / "out"), *([str(take)] if take else [])], env, SELF_TEST_TIMEOUT_S
        )
        report = json.loads(out.strip().splitlines()[-1]) if code is not None and out.strip() else {}
        if code is None:
            failures.append(f"self-test hung: killed after {SELF_TEST_TIMEOUT_S} s\n{err[-2000:]}")
        elif code != 0 or not report.get("ok"):
            failures.append(f"self-test failed (exit {code}): {report.get('failed', '')}\n{err[-3000:]}")
        rows.append(("start-up (process start to demo open)", f"{report.get('ready_s', float('nan')):.1f} s"))
        for method, r in report.get("methods", {}).items():
            rows.append((f"fill {method}", f"{r['filled']} gaps in {r['s']:.1f} s"))
        if "export" in report:
            e = report["export"]
            rows.append(("export", f"{e['gaps']} fills, missing samples {e['missing_before']} -> {e['missing_after']}"))
        rows.append(("self-test total", f"{secs:.1f} s"))
        src = REPO.parent / "shared" / "data" / "takes" / "85_02.c3d"
        if src.is_file():
            row, failed = helper_check(exe, src)
            rows.append(("auto's second process", row))
            if failed:
                failures.append(failed)

        missing = tmp / "no such take.c3d"
        code, out, err, secs = run(
            [str(exe), str(missing)], dict(env, MOCAPFILL_SMOKE_EXIT_MS="60000"), DIALOG_TIMEOUT_S
        )
        if code != 3 or "Cannot open take" not in err:
            failures.append(f"a dialog did not end the bundle (exit {code}, {secs:.0f} s): {err[-1000:]}")
        rows.append(("dialog in unattended mode", f"exit {code} after {secs:.1f} s"))

        code, out, err, _ = run([str(exe), "--install-desktop"], env, DIALOG_TIMEOUT_S)
        entry = tmp / "xdg" / "applications" / "mocapfill-gui.desktop"
        if sys.platform.startswith("linux"):
            exec_line = (
                next((ln[5:] for ln in entry.read_text().splitlines() if ln.startswith("Exec=")), "")
                if entry.exists()
                else ""
            )
            if code != 0 or shlex.split(exec_line)[:1] != [str(exe)]:
                failures.append(f"--install-desktop (exit {code}) wrote Exec={exec_line!r}: {err[-1000:]}")
            rows.append(("desktop entry Exec", exec_line))
    width = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:<{width}}  {v}" for k, v in rows))
    (dist / "smoke-report.json").write_text(json.dumps({"rows": rows, "failures": failures}, indent=1) + "\n")
    for f in failures:
        print(f"FAILED: {f}", file=sys.stderr)
    print("bundle smoke test: " + ("FAILED" if failures else "passed"))
    return 1 if failures else 0


if __name__ == "__main__":
    if shutil.which("xvfb-run") is None and not os.environ.get("DISPLAY") and sys.platform == "linux":
        sys.exit("smoke_test: needs a display or xvfb-run (apt-get install xvfb xauth)")
    sys.exit(main())
