"""Bad files give a clear error naming the file, quickly, with bounded memory, and no output.

Every test runs under each guard mode (tests/guard_modes.py): as this machine is, without the
``resource`` module (Windows), and under a hard ``ulimit -v 1200000`` (shared or cluster nodes).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from guard_modes import Guard
from helpers import run_cli
from mocapfill_gui.core.errors import TakeError

LIMIT_S = 30
MODES = ["native", "no-resource", "ulimit"]


@pytest.fixture(params=MODES)
def guard(request, tmp_path, monkeypatch):
    return Guard(request.param, tmp_path, monkeypatch)


def _cli(guard, *args, cwd=None):
    """The command in a process of its own: the guard modes change how that process runs."""
    return subprocess.run(
        guard.wrap([sys.executable, "-m", "mocapfill_gui.cli.main", *map(str, args)]),
        capture_output=True,
        text=True,
        timeout=LIMIT_S + 10,
        cwd=cwd,
    )


def _bad_files(src, tmp):
    data = src.read_bytes()
    files = {}
    files["missing"] = tmp / "nope.c3d"
    (tmp / "folder.c3d").mkdir()
    files["directory"] = tmp / "folder.c3d"
    (tmp / "empty.c3d").write_bytes(b"")
    files["empty"] = tmp / "empty.c3d"
    (tmp / "table.c3d").write_text("frame,x,y,z\n1,2,3,4\n" * 100)
    files["csv named .c3d"] = tmp / "table.c3d"
    (tmp / "half.c3d").write_bytes(data[: len(data) // 2])
    files["cut in half"] = tmp / "half.c3d"
    (tmp / "header_only.c3d").write_bytes(data[:512])
    files["header only"] = tmp / "header_only.c3d"
    (tmp / "nine_tenths.c3d").write_bytes(data[: len(data) * 9 // 10 + 3])
    files["cut at 90%"] = tmp / "nine_tenths.c3d"
    return files


@pytest.fixture
def bad_files(take_path, tmp_path):
    return _bad_files(take_path("01_01.c3d"), tmp_path)


def test_each_bad_file_is_a_clear_error(bad_files, guard):
    results = guard.load_many(bad_files.values())  # each bounded by its own time-out
    for (what, path), e in zip(bad_files.items(), results):
        assert isinstance(e, TakeError), what
        assert str(path.absolute()) in str(e), what
        assert "could not be read" not in e.problem, (what, e.problem)  # a real reason, not the guard failing
        print(f"{what:>16}: {e.problem}")


def test_truncated_file_says_truncated(bad_files, guard):
    with pytest.raises(TakeError, match="truncated"):
        guard.load(bad_files["cut in half"])


def test_good_takes_load_under_every_guard(take_path, guard):
    names = ["85_02.c3d", "01_01.c3d"]
    takes = guard.load_many([take_path(n) for n in names])
    for name, t in zip(names, takes):
        assert not isinstance(t, TakeError), (name, t)
        assert t.n_frames > 0 and t.n_markers > 40


def _corrupt(data: bytes, seed: int, n_bytes: int) -> bytes:
    """Overwrite random bytes in the parameter section (fixed seed: reproducible)."""
    rng = np.random.default_rng(seed)
    b = bytearray(data)
    start = (b[0] - 1) * 512 + 4
    end = start + b[start - 2] * 512 - 4
    for pos in rng.integers(start, end, size=n_bytes):
        b[pos] = int(rng.integers(0, 256))
    return bytes(b)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["01_01.c3d", "85_02.c3d"])
def test_corrupted_parameters_error_or_load_consistently(take_path, tmp_path, name, guard):
    """Each corrupted copy either loads with the original's data intact or is a clear error."""
    src = take_path(name)
    paths = []
    for seed in range(24):
        p = tmp_path / f"corrupt{seed}.c3d"
        p.write_bytes(_corrupt(src.read_bytes(), seed, n_bytes=1 + seed * 4))
        paths.append(p)
    ref, *results = guard.load_many([src, *paths], timeout=LIMIT_S)
    errors = loads = 0
    for p, t in zip(paths, results):
        if isinstance(t, TakeError):
            assert str(p) in str(t)
            assert "could not be read (" not in t.problem, t.problem  # the reader's reason, not a crash
            errors += 1
        else:
            loads += 1
            # a corruption that leaves the layout readable must not change what was read
            if t.n_frames == ref.n_frames and t.n_markers == ref.n_markers:
                assert (
                    np.array_equal(np.isnan(t.positions), np.isnan(ref.positions)) or t.layout.scale != ref.layout.scale
                )
    print(f"{name} ({guard.mode}): {errors} corrupted copies refused, {loads} loaded")
    assert errors > 0


# Runs the commands it is given, one after another, and prints their results and the peak memory of
# the largest of them (its loading child included). A process of its own: ru_maxrss of the test
# process's children would count the pages of every big process this test process started before
# (and of the test process itself, which Linux carries over to a child across exec).
PEAK_RUNNER = """
import json, os, resource, subprocess, sys
env = dict(os.environ, PYTHONPATH=os.environ.get("CHILD_PYTHONPATH", ""))  # the guard's mode: the commands'
out = []
for cmd in json.loads(sys.argv[1]):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=float(sys.argv[2]), env=env)
    out.append([p.returncode, p.stdout, p.stderr])
print(json.dumps({"runs": out, "peak_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


@pytest.mark.slow
def test_cli_bad_inputs_exit_1_leave_nothing_and_stay_under_2gb(bad_files, tmp_path, guard):
    import json

    commands, checks = [], []
    for what, path in bad_files.items():
        out = tmp_path / f"out_{path.stem}.c3d"
        for cmd in (["gaps", path], ["fill", path, "-o", out, "--method", "linear"]):
            commands.append(guard.wrap([sys.executable, "-m", "mocapfill_gui.cli.main", *map(str, cmd)]))
            checks.append((what, path))
    before = {p: p.read_bytes() for p in bad_files.values() if p.is_file()}
    env = dict(os.environ, CHILD_PYTHONPATH=os.environ.get("PYTHONPATH", ""))
    env.pop("PYTHONPATH", None)  # the runner itself is no Windows machine: it reads its peak with resource
    runner = subprocess.run(
        [sys.executable, "-c", PEAK_RUNNER, json.dumps(commands), str(LIMIT_S + 10)],
        capture_output=True, text=True, timeout=len(commands) * (LIMIT_S + 10) + 60, env=env,
    )  # fmt: skip
    assert runner.returncode == 0, runner.stderr
    result = json.loads(runner.stdout)
    for (what, path), (code, _, err) in zip(checks, result["runs"], strict=True):
        assert code == 1, (what, err)  # within the guard's time-out, or the run's own ends it
        assert str(path.absolute()) in err, (what, err)
        assert "Traceback" not in err
    for path in bad_files.values():
        assert not (tmp_path / f"out_{path.stem}.c3d").exists()
        if path in before:
            assert path.read_bytes() == before[path]
    peak_gb = result["peak_kb"] / 2**20
    assert peak_gb < 2.0, f"the largest command peaked at {peak_gb:.2f} GB"


def test_cli_usage_errors_exit_2():
    for args in ([], ["fill"], ["fill", "x.c3d"], ["fill", "x.c3d", "-o", "y.c3d", "--method", "magic"], ["nonsense"]):
        assert run_cli(*args).returncode == 2, args


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file; permission errors cannot be provoked")
def test_unreadable_file(take_path, tmp_path, guard):
    p = tmp_path / "locked.c3d"
    p.write_bytes(take_path("85_02.c3d").read_bytes())
    p.chmod(0)
    with pytest.raises(TakeError, match="permission denied"):
        guard.load(p)


def test_guard_times_out_a_reader_that_does_not_return(take_path, guard):
    with pytest.raises(TakeError, match="did not finish within"):
        guard.load(take_path("85_12.c3d"), timeout=0.01)
