"""Export under a bad day: folders that refuse writes, full disks, long names, killed and
concurrent writers. Each case names the output, leaves no partial file, and never touches the input.

Root (as on CI) writes through permission bits, so refusals of the file system are injected
where the write happens (os.open / write); kills and races are real processes.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import threading
import time

import numpy as np
import psutil
import pytest

from conftest import VENDORS
from mocapfill_gui.core import files
from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.gaps import find_gaps


@pytest.fixture
def filled(shared_take):
    """Vicon.c3d (it has real gaps) with its first gap filled by a straight line."""
    take = shared_take("Vicon.c3d", VENDORS)
    g = next(g for g in find_gaps(take.positions).gaps if g.start > 0 and g.stop < take.n_frames)
    a, b = take.positions[g.start - 1, g.marker], take.positions[g.stop, g.marker]
    values = a + (b - a) * np.linspace(0, 1, g.frames + 2)[1:-1, None]
    return take, {g: values}


def _refuse(monkeypatch, err: int):
    real = os.open

    def refusing(path, flags, *a, **k):
        if files.TMP_MARK in os.path.basename(str(path)):
            raise OSError(err, os.strerror(err), str(path))
        return real(path, flags, *a, **k)

    monkeypatch.setattr(files.os, "open", refusing)


@pytest.mark.parametrize(
    "err, words",
    [
        (errno.EACCES, "permission denied"),
        (errno.EROFS, "read-only file system"),
        (errno.ENOSPC, "no space left"),
        (errno.EPERM, "immutable"),
    ],
)
def test_a_folder_that_refuses_the_write_names_the_output(filled, tmp_path, monkeypatch, err, words):
    take, fills = filled
    before = take.path.read_bytes()
    out = tmp_path / "clean.c3d"
    _refuse(monkeypatch, err)
    with pytest.raises(ExportError) as e:
        export_take(take, fills, out)
    assert str(out) in str(e.value) and words in str(e.value)
    assert os.listdir(tmp_path) == [] and take.path.read_bytes() == before


def test_a_disk_that_fills_up_while_writing_leaves_nothing(filled, tmp_path, monkeypatch):
    take, fills = filled
    out = tmp_path / "clean.c3d"
    real_fsync = os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", full)
    with pytest.raises(ExportError, match="no space left"):
        export_take(take, fills, out)
    monkeypatch.setattr(files.os, "fsync", real_fsync)
    assert os.listdir(tmp_path) == []


def test_an_output_name_near_the_file_name_limit_is_written(filled, tmp_path):
    take, fills = filled
    out = tmp_path / ("x" * 246 + ".c3d")  # 250 characters: the temporary's name must not grow past 255
    export_take(take, fills, out)
    assert os.listdir(tmp_path) == [out.name]


def test_a_temporary_left_by_a_killed_export_goes_with_the_next_one(filled, tmp_path):
    take, fills = filled
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".clean.c3d.{files.writer_tag(pid=int(dead.stdout))}.0123456789ab{files.TMP_MARK}"
    stale.write_bytes(b"half a file")
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        busy = tmp_path / f".clean.c3d.{files.writer_tag(pid=live.pid)}.ba9876543210{files.TMP_MARK}"
        busy.write_bytes(b"another export still running")
        export_take(take, fills, tmp_path / "clean.c3d")
        assert not stale.exists() and busy.exists()  # a live writer's temporary is never touched
    finally:
        live.kill()
        live.wait()


def test_a_killed_writer_that_nothing_reaped_counts_as_gone(filled, tmp_path):
    """A batch worker killed with its nanny stays a zombie where nothing reaps orphans (CI's
    container): its temporary must still go (seen in CI: a .tmp left in the batch's output)."""
    take, fills = filled
    zombie = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        zombie.kill()
        _wait_until(lambda: psutil.Process(zombie.pid).status() == psutil.STATUS_ZOMBIE)
        stale = tmp_path / f".clean.c3d.{files.writer_tag(pid=zombie.pid)}.0123456789ab{files.TMP_MARK}"
        stale.write_bytes(b"half a file")
        export_take(take, fills, tmp_path / "clean.c3d")
        assert not stale.exists() and psutil.pid_exists(zombie.pid)  # swept while the zombie still exists
    finally:
        zombie.wait()


def _wait_until(ok, timeout=10.0):
    end = time.monotonic() + timeout
    while not ok():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.02)


def test_sigkill_during_an_export_leaves_no_output(filled, tmp_path):
    """A real kill in the middle of writing: the output never appears half-written."""
    take, fills = filled
    out = tmp_path / "clean.c3d"
    code = f"""
import os, signal, numpy as np
from mocapfill_gui.core import files
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
take = load_take({str(take.path)!r})
g = Gap({next(iter(fills)).marker}, {next(iter(fills)).start}, {next(iter(fills)).stop})
files.os.fsync = lambda fd: os.kill(os.getpid(), signal.SIGKILL)  # killed with the data written, not yet on disk
export_take(take, {{g: np.zeros((g.frames, 3))}}, {str(out)!r})
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == -9, p.stderr
    assert not out.exists() and [n for n in os.listdir(tmp_path) if files.TMP_MARK in n]
    export_take(take, fills, out)  # the next export cleans the killed one's temporary
    assert os.listdir(tmp_path) == [out.name]


def test_two_writers_of_one_new_output_never_replace_each_other(filled, tmp_path, monkeypatch):
    take, fills = filled
    out = tmp_path / "clean.c3d"
    real_publish = files.publish

    def other_writer_first(tmp, target, overwrite):  # another process finishes between our check and publish
        target.write_bytes(b"the other program's file")
        real_publish(tmp, target, overwrite)

    monkeypatch.setattr(files, "publish", other_writer_first)
    with pytest.raises(ExportError, match="another program"):
        export_take(take, fills, out)
    assert out.read_bytes() == b"the other program's file" and os.listdir(tmp_path) == [out.name]


def test_concurrent_exports_to_one_output_one_wins(filled, tmp_path):
    take, fills = filled
    out = tmp_path / "clean.c3d"
    results: list[str] = []
    start = threading.Barrier(4)

    def run():
        start.wait()
        try:
            export_take(take, fills, out)
            results.append("ok")
        except ExportError as e:
            results.append(str(e))

    threads = [threading.Thread(target=run) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results.count("ok") == 1, results
    assert os.listdir(tmp_path) == [out.name]
