"""The guard around the take reader: memory and time bounds without OS help, the child's own
address-space limit where it can be set, the child dying with its parent, no work folder left
behind, and the loader mode a frozen bundle uses."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from guard_modes import Guard, under_ulimit
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.loading import guard as load_guard
from mocapfill_gui.core.take import load_take

REPO = Path(__file__).resolve().parents[1]
HOG = "import time\nheap = []\nwhile True:\n    heap.append(bytearray(32 * 2**20))\n    time.sleep(0.005)\n"


def test_parent_ends_a_child_that_allocates_without_bound(take_path, monkeypatch):
    """No OS limit involved: the fake child ignores RLIMIT_AS; the parent's watch must end it."""
    monkeypatch.setattr(load_guard, "child_command", lambda args: [sys.executable, "-c", HOG])
    path = take_path("85_02.c3d")
    before = {c.pid for c in psutil.Process().children()}  # Xvfb of pytest-xvfb
    with pytest.raises(TakeError, match=r"more than .* MB of memory") as e:  # the watch, not the time-out
        load_take(path, timeout=60)
    assert str(path) in str(e.value)
    assert not [c for c in psutil.Process().children() if c.pid not in before and _live(c)]


def test_memory_cap_scales_with_the_file():
    small, big = load_guard.memory_cap(500_000), load_guard.memory_cap(160 * 2**20)
    assert small < 200 * 2**20  # no fixed 1.5 GB floor: a 0.5 MB take may not use 1.5 GB
    assert big > 3.1 * 160 * 2**20 + 34 * 2**20  # the measured need of a 160 MB float take


@pytest.mark.parametrize("mode", ["native", "macos", "no-resource"])
def test_child_limits_itself_only_where_the_os_lets_it(mode, tmp_path, monkeypatch):
    Guard(mode, tmp_path, monkeypatch)
    code = "from mocapfill_gui.core.loading.child import limit_address_space as f; print(f(200 * 2**20))"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    expected = {"native": "address space limited", "macos": "not set", "no-resource": "no address-space limit"}
    assert expected[mode] in p.stdout, p.stdout


def test_the_os_limit_stops_a_runaway_allocation_inside_the_child(tmp_path):
    """Where RLIMIT_AS can be set it bounds the child even between the parent's polls."""
    code = textwrap.dedent("""
        from mocapfill_gui.core.loading.child import limit_address_space
        print(limit_address_space(300 * 2**20))
        try:
            x = bytearray(2 * 2**30)
        except MemoryError:
            print("MemoryError")
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "MemoryError" in p.stdout, p.stdout + p.stderr


def test_child_never_asks_for_more_than_an_inherited_hard_limit():
    code = "from mocapfill_gui.core.loading.child import limit_address_space as f; print(f(8 * 2**30))"
    p = subprocess.run(under_ulimit([sys.executable, "-c", code]), capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "address space" in p.stdout, p.stdout + p.stderr


PARENT = textwrap.dedent("""
    import sys
    from mocapfill_gui.core.take import load_take
    while True:
        load_take(sys.argv[1])
""")


def _live(p: psutil.Process) -> bool:
    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_child_dies_with_a_killed_parent_and_leaves_no_work_folder(take_path, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(os.environ, TMPDIR=str(tmp))
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(take_path("85_12.c3d"))], env=env)
    child = None
    try:
        deadline = time.monotonic() + 60
        while child is None and time.monotonic() < deadline:
            kids = psutil.Process(parent.pid).children()
            if kids:
                child = kids[0]
                child.suspend()  # hold it mid-load while its parent dies
            else:
                time.sleep(0.002)
        assert child is not None, "the parent started no reader"
        assert list(tmp.glob(f"{load_guard.TMP_PREFIX}*")), "the reader's work folder is missing"
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        child.resume()
        deadline = time.monotonic() + 20
        while _live(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _live(child), "the reader outlived its killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()
        if child is not None and _live(child):
            child.kill()
    assert not list(tmp.glob(f"{load_guard.TMP_PREFIX}*")), "the killed load left its work folder"


def _dead_pid() -> tuple[int, float]:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    started = psutil.Process(p.pid).create_time()
    p.wait()
    return p.pid, started


def test_a_load_sweeps_work_folders_that_killed_loads_left(tmp_path):
    me = psutil.Process()
    dead, alive, orphan_old, orphan_new = (tmp_path / f"{load_guard.TMP_PREFIX}{n}" for n in "abcd")
    for folder in (dead, alive, orphan_old, orphan_new):
        folder.mkdir()
        (folder / load_guard.RESULT).write_bytes(b"x" * 1000)
    pid, started = _dead_pid()
    (dead / load_guard.OWNER).write_text(json.dumps({"pid": pid, "started": started}))
    (alive / load_guard.OWNER).write_text(json.dumps({"pid": me.pid, "started": me.create_time()}))
    old = time.time() - 2 * load_guard.STALE_AFTER_S
    os.utime(orphan_old, (old, old))
    assert load_guard.sweep_stale_folders(tmp_path) == 2
    assert not dead.exists() and not orphan_old.exists()
    assert alive.exists() and orphan_new.exists()  # a live load, and one that is just starting


def test_frozen_bundle_reads_takes_through_its_own_loader_mode(take_path, tmp_path, monkeypatch):
    """Inside a bundle sys.executable is the application: the guard re-runs it with CHILD_FLAG,
    and the application's entry point hands over to the loader (here: mocapfill-gui's)."""
    app = tmp_path / "mocapfill-gui"
    app.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m mocapfill_gui "$@"\n')
    app.chmod(app.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(sys, "frozen", True, raising=False)
    monkeypatch.setattr(sys, "executable", str(app))
    assert load_guard.child_command(["a"])[:2] == [str(app), load_guard.CHILD_FLAG]
    take = load_take(take_path("85_02.c3d"))
    assert take.n_frames == 810
    with pytest.raises(TakeError, match=r"too short for a C3D header"):
        (tmp_path / "x.c3d").write_bytes(b"not a c3d file at all" * 3)
        load_take(tmp_path / "x.c3d")


def test_the_cli_entry_point_has_the_loader_mode_too(take_path, tmp_path):
    folder = tmp_path / "work"
    folder.mkdir()
    cmd = [sys.executable, "-m", "mocapfill_gui.cli.main", load_guard.CHILD_FLAG]
    p = subprocess.Popen([*cmd, str(take_path("85_02.c3d")), str(folder), str(2**28)], stdin=subprocess.PIPE)
    assert p.wait(60) == 0  # stdin stays open: the child sees a live parent
    p.stdin.close()
    assert (folder / load_guard.RESULT).is_file()
