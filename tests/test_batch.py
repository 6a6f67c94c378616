"""``mocapfill batch`` on real Dask: a LocalCluster, and a scheduler with two workers started as
separate processes; results byte-identical to ``mocapfill fill`` take by take; resume after a
kill; a bad take costs one line; Ctrl+C stops cleanly."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers import write_with_gaps
from mocapfill_gui.core.take import load_take

pytestmark = pytest.mark.slow
CLI = [sys.executable, "-m", "mocapfill_gui.cli.main"]
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    """Four takes in two folders: 85_02 and 01_01 with gaps cut in, Vicon's natural gaps, a short HDM piece."""
    from conftest import TAKES, VENDORS, data_file

    root = tmp_path_factory.mktemp("archive")
    (root / "session1").mkdir()
    (root / "session2").mkdir()
    t = load_take(data_file(TAKES, "85_02.c3d"))
    write_with_gaps(t, [(t.canonical.index("LWRA"), 200, 260), (t.canonical.index("RKNE"), 400, 430)],
                    root / "session1" / "85_02_cut.c3d")  # fmt: skip
    t = load_take(data_file(TAKES, "01_01.c3d"))
    write_with_gaps(t, [(t.canonical.index("LELB"), 600, 660)], root / "session1" / "01_01_cut.c3d")
    shutil.copy(data_file(VENDORS, "Vicon.c3d"), root / "session2" / "Vicon.c3d")
    shutil.copy(data_file(VENDORS, "Vicon_25Hz_upper_body.c3d"), root / "session2" / "upper.c3d")
    return root


def _batch(*args, timeout=900, **kw):
    return subprocess.run([*CLI, "batch", *map(str, args)], capture_output=True, text=True, timeout=timeout, **kw)


def _report(out):
    return json.loads((out / "mocapfill-batch-report.json").read_text())


def test_a_batch_equals_mocapfill_fill_take_by_take(archive, tmp_path):
    out = tmp_path / "out"
    p = _batch(archive, "-o", out, "--method", "rigid", "--workers", "2")
    assert p.returncode == 0, p.stderr
    doc = _report(out)
    assert doc["summary"]["filled"] == 4 and doc["summary"]["failed"] == 0
    assert {t["take"] for t in doc["takes"]} == {"session1/85_02_cut.c3d", "session1/01_01_cut.c3d",
                                                 "session2/Vicon.c3d", "session2/upper.c3d"}  # fmt: skip
    assert len(doc["gaps"]) == sum(t["gaps"] for t in doc["takes"]) > 30
    assert (out / "mocapfill-batch-report.csv").read_text().count("\ngap,") == len(doc["gaps"])
    for t in doc["takes"]:
        alone = tmp_path / "alone.c3d"
        q = subprocess.run([*CLI, "fill", t["source"], "-o", alone, "--method", "rigid", "--overwrite"],
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert q.returncode == 0, q.stderr
        assert (out / t["take"]).read_bytes() == alone.read_bytes(), t["take"]


def test_auto_chooses_the_same_in_a_batch_as_alone(archive, tmp_path):
    src = archive / "session1" / "85_02_cut.c3d"
    out = tmp_path / "out"
    p = _batch(src, "-o", out, "--workers", "1")  # auto is the default method
    assert p.returncode == 0, p.stderr
    alone = tmp_path / "alone.c3d"
    q = subprocess.run([*CLI, "fill", src, "-o", alone], capture_output=True, text=True, timeout=600)
    assert q.returncode == 0, q.stderr
    assert (out / src.name).read_bytes() == alone.read_bytes()
    methods = {g["method"] for g in _report(out)["gaps"]}
    assert methods and all(m.startswith("auto:") for m in methods)


def test_a_rerun_resumes_and_a_bad_take_costs_one_line(archive, tmp_path):
    src = tmp_path / "src"
    shutil.copytree(archive, src)
    (src / "session2" / "broken.c3d").write_bytes((src / "session2" / "Vicon.c3d").read_bytes()[:100_000])
    out = tmp_path / "out"
    first = _batch(src, "-o", out, "--method", "linear", "--workers", "2")
    assert first.returncode == 1, first.stderr  # one take failed
    doc = _report(out)
    failed = [t for t in doc["takes"] if t["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["take"] == "session2/broken.c3d" and "truncated" in failed[0]["error"]
    assert doc["summary"]["filled"] == 4 and not (out / "session2" / "broken.c3d").exists()
    again = _batch(src, "-o", out, "--method", "linear", "--workers", "2")
    doc2 = _report(out)
    assert doc2["summary"]["up_to_date"] == 4 and doc2["summary"]["filled"] == 0, again.stderr
    assert len(doc2["gaps"]) == len(doc["gaps"])  # the report still lists every gap of the skipped takes
    other = _batch(src, "-o", out, "--method", "spline", "--workers", "2")  # other settings: redone
    assert _report(out)["summary"]["filled"] == 4, other.stderr


def test_a_rerun_with_nothing_to_do_starts_no_cluster(archive, tmp_path):
    out = tmp_path / "out"
    first = _batch(archive / "session1", "-o", out, "--method", "linear", "--workers", "1")
    assert first.returncode == 0, first.stderr
    # nothing listens at this address: a batch that started a cluster (or a client) would fail
    again = _batch(archive / "session1", "-o", out, "--method", "linear", "--scheduler", "tcp://127.0.0.1:9")
    assert again.returncode == 0, again.stderr
    assert "all 2 takes are up to date" in again.stderr
    assert _report(out)["summary"]["up_to_date"] == 2


def test_an_output_the_batch_did_not_write_is_never_replaced(archive, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "Vicon.c3d").write_bytes(
        b"a colleague's file"
    )  # where session2/Vicon.c3d goes (paths relative to the source)
    p = _batch(archive / "session2", "-o", out, "--method", "linear", "--workers", "1")
    assert p.returncode == 1 and "not written by this batch" in p.stderr, p.stderr
    assert (out / "Vicon.c3d").read_bytes() == b"a colleague's file" and (out / "upper.c3d").is_file()
    p = _batch(archive / "session2", "-o", out, "--method", "linear", "--workers", "1", "--overwrite")
    assert p.returncode == 0 and load_take(out / "Vicon.c3d").n_frames > 0


def _wait_for(predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.2)
    return False


def _done_records(out):
    folder = out / ".mocapfill-batch" / "records"
    if not folder.is_dir():
        return 0
    return sum(json.loads(p.read_text()).get("state") == "done" for p in folder.glob("*.json"))


@pytest.fixture(scope="module")
def long_archive(archive, tmp_path_factory):
    """The archive and 20 more copies of its cut takes: a rigid take fills in well under a second,
    so four takes could all be done before a stop sent after the first one lands."""
    root = tmp_path_factory.mktemp("long_archive")
    shutil.copytree(archive, root, dirs_exist_ok=True)
    for i in range(10):
        for name in ("85_02_cut", "01_01_cut"):
            shutil.copy(archive / "session1" / f"{name}.c3d", root / "session1" / f"{name}_{i}.c3d")
    return root


def _ctrl_c_handled() -> None:
    """The batch as a terminal starts it: a child inherits an ignored SIGINT (a shell's background
    job, or a test worker left so), and a batch that ignores Ctrl+C rightly runs to its end (seen
    once on CI: all 24 takes filled, exit 0)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGKILL])
def test_stopped_half_way_then_resumed(long_archive, tmp_path, how):
    archive, total = long_archive, 24
    out = tmp_path / "out"
    cmd = [*CLI, "batch", str(archive), "-o", str(out), "--method", "rigid", "--workers", "1"]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_ctrl_c_handled,
    )
    try:
        assert _wait_for(lambda: _done_records(out) >= 1, 300), "no take finished"
        os.killpg(proc.pid, how) if how == signal.SIGKILL else proc.send_signal(how)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    if how == signal.SIGINT:
        assert proc.returncode == 130 and "interrupted" in stderr, stderr
        assert _report(out)["summary"]["interrupted"]
    leftovers = [p for p in out.rglob("*") if ".tmp" in p.name]
    assert not leftovers, leftovers  # no partial output, whatever the moment of the stop
    done_before = _done_records(out)
    p = _batch(archive, "-o", out, "--method", "rigid", "--workers", "1")
    s = _report(out)["summary"]
    assert done_before < total  # the stop did land half way
    assert p.returncode == 0 and s["up_to_date"] >= done_before and s["up_to_date"] + s["filled"] == total, p.stderr


def test_a_scheduler_and_two_workers_started_separately(archive, tmp_path):
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--dashboard-address", ":0", "--host", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]  # fmt: skip
    try:
        assert _wait_for(sched_file.exists, 60), "the scheduler did not start"
        time.sleep(0.5)
        for _ in range(2):
            procs.append(subprocess.Popen([str(BIN / "dask"), "worker", "--scheduler-file", str(sched_file),
                                           "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))  # fmt: skip
        address = json.loads(sched_file.read_text())["address"]
        out = tmp_path / "out"
        batch = subprocess.Popen([*CLI, "batch", str(archive), "-o", str(out), "--method", "rigid", "--scheduler",
                                  address], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
        procs.append(batch)
        assert _wait_for(lambda: _done_records(out) >= 1, 300), "no take finished"
        procs[1].kill()  # a worker dies in the middle of the batch: its take goes to the other one
        stdout, stderr = batch.communicate(timeout=600)
        assert batch.returncode == 0, stderr
        s = _report(out)["summary"]
        # the kill may land after the worker wrote a take's output and record but before the scheduler
        # heard of it: the retry then finds that take up to date; no take may be lost or fail
        assert address in stderr and s["filled"] + s["up_to_date"] == 4 and s["failed"] == 0, stdout + stderr
        assert not [p for p in out.rglob("*") if ".tmp" in p.name]
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()


def test_a_prior_built_on_workers_equals_one_built_alone(take_path, tmp_path):
    sources = [take_path("85_02.c3d"), take_path("HDM_mm_01-02_03_120.c3d"), take_path("01_01.c3d")]
    for name, extra in (("alone", []), ("workers", ["--workers", "2"])):
        p = subprocess.run([*CLI, "prior", "build", *map(str, sources), "-o", str(tmp_path / name), *extra],
                           capture_output=True, text=True, timeout=600)  # fmt: skip
        assert p.returncode == 0, p.stderr

    def content(db):
        m = json.loads((db / "manifest.json").read_text())
        return [(c["name"], c["sha256"], c["frames"], {w: a["sha256"] for w, a in c["arrays"].items()})
                for c in m["chunks"]]  # fmt: skip

    assert content(tmp_path / "alone") == content(tmp_path / "workers")
