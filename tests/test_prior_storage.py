"""Prior databases on a bad day: damaged manifests, swapped chunks, killed and concurrent writers,
full disks. Every case is one clear error naming the database (CLI exit 1, no traceback) and never
a fill from damaged data."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import threading

import numpy as np
import pytest

from helpers import run_cli
from mocapfill_gui.engine.prior import storage
from mocapfill_gui.engine.prior.database import PriorError, build_database
from mocapfill_gui.engine.prior.storage import (
    add_to_database,
    load_database,
    save_database,
    verify_database,
)


@pytest.fixture(scope="module")
def base(tmp_path_factory, request):
    """A database of 85_02 and HDM (two chunks), and one of another marker set (Vicon)."""
    from conftest import TAKES, VENDORS, data_file

    root = tmp_path_factory.mktemp("dbs")
    save_database(build_database([data_file(TAKES, "85_02.c3d"), data_file(TAKES, "HDM_mm_01-02_03_120.c3d")]),
                  root / "cmu")  # fmt: skip
    save_database(build_database([data_file(VENDORS, "Vicon.c3d")]), root / "vicon")
    return root


@pytest.fixture
def db(base, tmp_path):
    shutil.copytree(base / "cmu", tmp_path / "db")
    return tmp_path / "db"


def _cli(*args):
    return run_cli(*args)


def _manifest(db):
    return json.loads((db / "manifest.json").read_text())


def _write_manifest(db, meta):
    (db / "manifest.json").write_text(meta if isinstance(meta, str) else json.dumps(meta))


DAMAGE = {
    "a JSON array": lambda m: "[1, 2, 3]",
    "null": lambda m: "null",
    "labels missing": lambda m: {k: v for k, v in m.items() if k != "labels"},
    "chunks missing": lambda m: {k: v for k, v in m.items() if k != "chunks"},
    "rate a string": lambda m: {**m, "chunks": [{**m["chunks"][0], "rate": "120"}, *m["chunks"][1:]]},
    "frames negative": lambda m: {**m, "chunks": [{**m["chunks"][0], "frames": -1}, *m["chunks"][1:]]},
    "folder escapes": lambda m: {**m, "chunks": [{**m["chunks"][0], "folder": "../../etc"}, *m["chunks"][1:]]},
    "cluster not in labels": lambda m: {**m, "cluster": ["A", "B", "C"]},
    "deeply nested": lambda m: "[" * 100_000 + "]" * 100_000,
    "not JSON": lambda m: "{labels: oops",
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_manifest_is_one_clear_error_everywhere(db, take_path, tmp_path, damage):
    _write_manifest(db, DAMAGE[damage](_manifest(db)))
    with pytest.raises(PriorError) as e:
        load_database(db)
    assert str(db) in str(e.value) and "manifest.json" in str(e.value)
    for args in (
        ("prior", "info", db),
        ("prior", "add", db, take_path("85_12.c3d")),
        ("fill", take_path("01_01.c3d"), "-o", tmp_path / "out.c3d", "--method", "prior", "--prior", db),
    ):
        p = _cli(*args)
        assert p.returncode == 1 and "Traceback" not in p.stderr, (args, p.stderr)
        assert str(db) in p.stderr and "manifest.json" in p.stderr, p.stderr
    assert not (tmp_path / "out.c3d").exists()


def test_a_chunk_folder_gone_missing_is_named(db):
    shutil.rmtree(db / "chunks" / _manifest(db)["chunks"][1]["folder"])
    with pytest.raises(PriorError, match="array file is missing"):
        load_database(db)


@pytest.mark.parametrize("what", ["pose", "present"])
def test_an_array_swapped_in_from_another_chunk_is_refused(db, what):
    a, b = (db / "chunks" / c["folder"] for c in _manifest(db)["chunks"])
    shutil.copy(b / f"{what}.npy", a / f"{what}.npy")
    with pytest.raises(PriorError, match=r"another take or database|checksum"):
        load_database(db)


def test_a_chunk_of_another_database_is_refused(db, base):
    a = db / "chunks" / _manifest(db)["chunks"][0]["folder"]
    vicon = base / "vicon" / "chunks" / _manifest(base / "vicon")["chunks"][0]["folder"]
    for w in storage.ARRAYS:
        shutil.copy(vicon / f"{w}.npy", a / f"{w}.npy")
    with pytest.raises(PriorError, match="another take or database"):
        load_database(db)


def test_a_same_shaped_swap_is_caught_by_the_checksum(db):
    """Same length, other content: only the checksum can tell (the sampled one at open, the full one in verify)."""
    folder = db / "chunks" / _manifest(db)["chunks"][0]["folder"]
    arr = np.load(folder / "vel.npy")
    arr[::7] += 1.0  # damaged content, shape and size unchanged
    np.save(folder / "vel.npy", arr)
    with pytest.raises(PriorError, match="checksum"):
        load_database(db)


def test_verify_checks_every_byte(db):
    assert verify_database(db) == []
    p = _cli("prior", "verify", db)
    assert p.returncode == 0 and "every array matches" in p.stdout
    folder = db / "chunks" / _manifest(db)["chunks"][0]["folder"]
    f = folder / "acc.npy"
    data = bytearray(f.read_bytes())
    middle = len(data) // 2 + 1234  # between the sampled blocks
    data[middle] ^= 0xFF
    f.write_bytes(bytes(data))
    problems = verify_database(db)
    assert len(problems) == 1 and "acc.npy" in problems[0]
    assert _cli("prior", "verify", db).returncode == 1


def test_sigkill_during_add_leaves_a_working_database_and_the_next_add_works(db, take_path):
    code = f"""
import os, signal
from mocapfill_gui.engine.prior import storage
calls = []
real = os.fsync
def killing(fd):
    calls.append(fd)
    if len(calls) == 2:  # the second array of the new chunk: half a chunk on disk
        os.kill(os.getpid(), signal.SIGKILL)
    real(fd)
storage.os.fsync = killing
storage.add_to_database({str(db)!r}, [{str(take_path("85_12.c3d"))!r}])
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == -9, p.stderr
    assert [n for n in os.listdir(db / "chunks") if n.startswith(storage.TMP_PREFIX)]  # the killed add's leftovers
    assert len(load_database(db).chunks) == 2  # still the database it was
    assert _cli("prior", "info", db).returncode == 0
    grown, new = add_to_database(db, [take_path("85_12.c3d")])
    assert len(new) == 1 and len(grown.chunks) == 3
    assert sorted(os.listdir(db / "chunks")) == sorted(c.folder for c in grown.chunks)  # leftovers swept


def test_a_chunk_folder_left_by_an_older_interrupted_add_does_not_block_adds(db, take_path):
    (db / "chunks" / "00002").mkdir()  # what the old code left behind after a kill
    (db / "chunks" / "00002" / "pose.npy").write_bytes(b"half")
    _, new = add_to_database(db, [take_path("85_12.c3d")])
    assert len(new) == 1 and verify_database(db) == []


def test_two_concurrent_adds_both_land(db, take_path):
    results: dict[str, object] = {}

    def add(name):
        try:
            results[name] = add_to_database(db, [take_path(name)])[1]
        except Exception as e:
            results[name] = e

    threads = [threading.Thread(target=add, args=(n,)) for n in ("85_12.c3d", "01_01.c3d")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(isinstance(r, list) and len(r) == 1 for r in results.values()), results
    assert sorted(c.name for c in load_database(db).chunks) == ["01_01", "85_02", "85_12", "HDM_mm_01-02_03_120"]


def test_build_onto_an_existing_database_is_refused_before_any_work(db, take_path):
    p = _cli("prior", "build", take_path("85_12.c3d"), "-o", db)
    assert p.returncode == 1 and "already a prior database" in p.stderr and "prior add" in p.stderr
    assert "reading" not in p.stderr  # refused before reading a single take
    assert len(load_database(db).chunks) == 2


def test_a_full_disk_during_build_leaves_nothing(tmp_path, take_path, monkeypatch):
    built = build_database([take_path("85_02.c3d")])
    real = np.save
    calls = []

    def full(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*a, **k)

    monkeypatch.setattr(storage.np, "save", full)
    with pytest.raises(PriorError, match="no space left") as e:
        save_database(built, tmp_path / "new-db")
    assert str(tmp_path / "new-db") in str(e.value)
    assert os.listdir(tmp_path) == []  # no database, no half of one


def test_adding_sources_none_of_which_fit_is_an_error(db, vendor_path, tmp_path):
    folder = tmp_path / "others"
    folder.mkdir()
    (folder / "v.c3d").symlink_to(vendor_path("Vicon.c3d"))
    p = _cli("prior", "add", db, folder)
    assert p.returncode == 1 and "none of the" in p.stderr and "v.c3d" in p.stderr, p.stderr


def test_files_are_written_with_the_users_umask(take_path, tmp_path):
    old = os.umask(0o022)
    try:
        save_database(build_database([take_path("85_02.c3d")]), tmp_path / "shared-db")
    finally:
        os.umask(old)
    for p in [tmp_path / "shared-db" / "manifest.json", *(tmp_path / "shared-db" / "chunks").rglob("*.npy")]:
        assert p.stat().st_mode & 0o777 == 0o644, p  # a colleague in the group can read it
