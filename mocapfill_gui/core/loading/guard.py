"""Run the take parser in a child process whose time and memory are bounded on every OS.

Why a child at all: a corrupt file must cost the technician an error message, never the
application or the machine: some parsers allocate without bound and never return
(docs/architecture.md, "Loading a take").

The bounds hold on Linux, Windows and macOS alike because the parent enforces them: it polls
the child's resident memory (psutil) and ends it past a cap that scales with the file, and ends
it at the time-out. Where the OS can also cap the child's address space (``RLIMIT_AS``,
Linux), the child sets that as an extra, below any hard limit it inherited; a limit that
cannot be set never fails a load (Windows has no ``resource`` module, macOS refuses to lower
``RLIMIT_AS``, a cluster node may already impose ``ulimit -v``).

The child is this interpreter with ``-m mocapfill_gui.core.loading.child``, or, inside a frozen
bundle (where ``sys.executable`` is the application itself), the application started with
``CHILD_FLAG`` as its first argument: the entry points hand that over to the loader
(``mocapfill_gui/process_modes.py``). What
both sides share (flag, file names, exit codes) is in ``protocol``.

The child dies with its parent: its stdin is a pipe only the parent holds, and when that
closes (the parent was killed) the child removes its output and exits. The work folder
carries the parent's pid, so a load also removes folders that a killed pair left behind.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.loading.protocol import CHILD_FLAG, CHILD_MODULE, ERROR, OWNER, RESULT, STDERR, TMP_PREFIX

log = logging.getLogger(__name__)
# Measured on Linux (Python 3.11, numpy 2): the child after its imports holds 34 MB resident
# (106 MB address space); parsing a 160 MB float file peaks at 521 MB (3.1 x the file), an
# int16 file at about 5 x. The cap leaves room for other platforms' libraries and for int files.
BASE_BYTES = 128 * 2**20
PER_FILE_BYTE = 12
ADDRESS_SPACE_EXTRA = 256 * 2**20  # the OS limit counts mappings as well as touched memory
POLL_S = 0.02
STALE_AFTER_S = 60.0  # a work folder without its owner note is only removed when this old


def memory_cap(file_size: int) -> int:
    """Resident bytes the child may use for a file of ``file_size`` bytes."""
    return BASE_BYTES + PER_FILE_BYTE * int(file_size)


def child_command(args: list[str]) -> list[str]:
    if getattr(sys, "frozen", False):  # PyInstaller and friends: the executable is the application
        return [sys.executable, CHILD_FLAG, *args]
    return [sys.executable, "-m", CHILD_MODULE, *args]


def child_env() -> dict[str, str]:
    # one BLAS thread: the child does no linear algebra, and every thread reserves address space
    return dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")


def process_memory(p: psutil.Process) -> int:
    info = p.memory_info()
    if sys.platform == "win32":  # working set, or committed private bytes when larger
        return max(info.rss, getattr(info, "private", 0), info.vms)
    return info.rss


def _process_alive(pid: int, started: float) -> bool:
    try:
        return abs(psutil.Process(pid).create_time() - started) < 1.0
    except (psutil.Error, OSError):
        return False


def sweep_stale_folders(tmp_root: Path | None = None) -> int:
    """Remove work folders whose parent process is gone (both were killed); returns how many."""
    root = Path(tmp_root or tempfile.gettempdir())
    removed = 0
    try:
        folders = [p for p in root.glob(f"{TMP_PREFIX}*") if p.is_dir()]
    except OSError:
        return 0
    for folder in folders:
        try:
            if hasattr(os, "getuid") and folder.stat().st_uid != os.getuid():
                continue  # another user's load on a shared machine
            try:
                owner = json.loads((folder / OWNER).read_text())
                stale = not _process_alive(int(owner["pid"]), float(owner["started"]))
            except (OSError, ValueError, KeyError, TypeError):
                stale = time.time() - folder.stat().st_mtime > STALE_AFTER_S
        except OSError:
            continue
        if stale:
            shutil.rmtree(folder, ignore_errors=True)
            removed += not folder.exists()
    if removed:
        log.info("removed %d work folders left by killed loads in %s", removed, root)
    return removed


def new_folder() -> Path:
    folder = Path(tempfile.mkdtemp(prefix=TMP_PREFIX))
    me = psutil.Process()
    (folder / OWNER).write_text(json.dumps({"pid": me.pid, "started": me.create_time()}))
    return folder


def load_in_child(path: Path, timeout: float):
    """Parse ``path`` in a bounded child and return what it parsed (a ``Take``)."""
    sweep_stale_folders()
    size = path.stat().st_size
    cap = memory_cap(size)
    folder = new_folder()
    try:
        return _run(path, folder, cap, timeout, size)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _run(path: Path, folder: Path, cap: int, timeout: float, size: int):
    import pickle

    budget = cap - BASE_BYTES + ADDRESS_SPACE_EXTRA
    cmd = child_command([str(path), str(folder), str(budget)])
    flags = getattr(subprocess, "CREATE_NO_WINDOW", 0) if sys.platform == "win32" else 0
    with open(folder / STDERR, "wb") as err:
        proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=err, env=child_env(), creationflags=flags
        )
    peak = 0
    try:
        peak = _watch(proc, path, cap, timeout, size)
    finally:
        end_child(proc)
    mb = 2**20
    log.debug("reader child of %s: exit %s, peak %.0f MB (cap %.0f MB)", path, proc.returncode, peak / mb, cap / mb)
    result = folder / RESULT
    if proc.returncode == 0 and result.is_file():
        with open(result, "rb") as f:
            return pickle.load(f)
    raise TakeError(path, failure(folder, proc.returncode, cap, size))


def _watch(proc: subprocess.Popen, path: Path, cap: int, timeout: float, size: int) -> int:
    """Wait for the child; end it past the memory cap or the time-out. Returns its peak memory."""
    deadline = time.monotonic() + timeout
    try:
        watched: psutil.Process | None = psutil.Process(proc.pid)
    except psutil.Error:
        watched = None  # already gone; its exit code tells
    peak = 0
    while True:
        try:
            proc.wait(POLL_S)
            return peak
        except subprocess.TimeoutExpired:
            pass
        if watched is not None:
            try:
                peak = max(peak, process_memory(watched))
            except psutil.Error:
                watched = None
        if peak > cap:
            proc.kill()
            raise TakeError(path, too_much_memory(cap, size))
        if time.monotonic() > deadline:
            proc.kill()
            raise TakeError(path, f"reading the file did not finish within {timeout:g} s; it is probably corrupt")


def too_much_memory(cap: int, size: int) -> str:
    return (
        f"reading the file needed more than {cap / 2**20:.0f} MB of memory, more than its size "
        f"({size / 2**20:.1f} MB) can justify; it is probably corrupt"
    )


def failure(folder: Path, code: int | None, cap: int, size: int) -> str:
    try:
        report = json.loads((folder / ERROR).read_text())
    except (OSError, ValueError):
        report = {}
    if report.get("kind") == "take":
        return str(report.get("problem", "the file could not be read"))
    if report.get("kind") == "memory":
        return too_much_memory(cap, size)
    if report.get("kind") == "crash":
        return f"the file could not be read ({report.get('problem')})"
    try:
        lines = (folder / STDERR).read_text(errors="replace").strip().splitlines()
    except OSError:
        lines = []
    last = lines[-1] if lines else f"reader exited with code {code}"
    if "MemoryError" in last:
        return too_much_memory(cap, size)
    return f"the file could not be read ({last})"


def end_child(proc: subprocess.Popen) -> None:
    """Kill a reader child that is still running and close the pipe it dies by."""
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)
    if proc.stdin is not None:
        proc.stdin.close()
