"""One writer per take: a second instance opens the review read-only, says who writes it, and
never writes or removes a file of it; a lock left by a killed instance is taken over, by one
opener only."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.lock import LOCK_NAME
from mocapfill_gui.review.session import ACCEPTED, Decide, History, SetCandidates
from mocapfill_gui.review.store import ReviewLocked, ReviewStore, open_session

REPO = Path(__file__).resolve().parents[1]
HOLDER = textwrap.dedent("""
    import sys
    import numpy as np
    from mocapfill_gui.core.files import create_temp
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import GapFill
    from mocapfill_gui.engine.fill_meta import Family, MethodRef
    from mocapfill_gui.review.session import ACCEPTED, Decide, History, SetCandidates
    from mocapfill_gui.review.store import open_session

    LINEAR = MethodRef.of("linear", Family.CLASSIC)
    take = load_take(sys.argv[1])
    session, store, _, _ = open_session(take)
    h = History(session)
    for i, g in enumerate(session.gaps[:3]):
        h.push(SetCandidates(session, [GapFill(g, np.full((g.frames, 3), 10.0 + i), LINEAR)]))
    h.push(Decide(session, [session.gaps[0]], ACCEPTED))
    fd, tmp = create_temp(store._cand_path("0123456789abcdef"), suffix=".npz")  # a write under way
    print("ready", store.folder, tmp, flush=True)
    sys.stdin.readline()
    store.close()
    print("closed", flush=True)
    sys.stdin.readline()
""")

LINEAR = MethodRef.of("linear", Family.CLASSIC)


@pytest.fixture
def take_copy(take_path, tmp_path):
    p = tmp_path / "takes" / "01_01.c3d"
    p.parent.mkdir()
    p.write_bytes(take_path("01_01.c3d").read_bytes())
    return p


def _start_holder(take: Path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(take)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    )
    line = proc.stdout.readline().split()
    assert line and line[0] == "ready", line
    return proc, Path(line[1]), Path(line[2])


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.name != LOCK_NAME}


def test_second_instance_is_read_only_says_who_and_touches_nothing(take_copy):
    proc, folder, in_progress = _start_holder(take_copy)
    try:
        before = _files(folder)
        take = load_take(take_copy)
        session, store, restored, problem = open_session(take)
        assert store.folder == folder and store.read_only
        assert store.holder.pid == proc.pid and store.holder.user and store.holder.host
        assert str(proc.pid) in store.holder.describe()
        assert restored == 3 and not problem  # it shows what the holder saved
        assert session.entry(session.gaps[0]).state == ACCEPTED
        g = session.gaps[-1]
        with pytest.raises(ReviewLocked, match="read-only"):
            store.save(session)
        with pytest.raises(ReviewLocked):
            store.prewrite(GapFill(g, np.ones((g.frames, 3)), LINEAR))
        with pytest.raises(ReviewLocked):  # a decision cannot be saved, so it is refused by the autosave
            History(session).push(Decide(session, [session.gaps[1]], ACCEPTED))
        store.close()
        assert _files(folder) == before  # nothing written, nothing removed (the holder's temporary too)
        assert in_progress.exists()
        proc.stdin.write("\n")
        proc.stdin.flush()
        assert proc.stdout.readline().strip() == "closed"
        # once the holder closed, the next instance writes, and has everything the holder saved
        _session2, store2, restored2, _ = open_session(load_take(take_copy))
        assert not store2.read_only and restored2 == 3
        assert not in_progress.exists()  # now swept: its writer no longer holds the folder
        note = json.loads((folder / LOCK_NAME).read_text())
        assert note["pid"] == os.getpid()
        store2.close()
    finally:
        proc.kill()
        proc.wait(10)


def test_lock_of_a_killed_instance_is_taken_over(take_copy):
    proc, folder, _ = _start_holder(take_copy)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    assert json.loads((folder / LOCK_NAME).read_text())["pid"] == proc.pid  # its note is still there
    session, store, restored, _ = open_session(load_take(take_copy))
    assert not store.read_only and restored == 3
    assert store.holder.pid == os.getpid()
    assert json.loads((folder / LOCK_NAME).read_text())["pid"] == os.getpid()
    g = session.gaps[-1]
    History(session).push(SetCandidates(session, [GapFill(g, np.ones((g.frames, 3)), LINEAR)]))
    store.close()


RACER = textwrap.dedent("""
    import sys, time
    from mocapfill_gui.review.lock import ReviewLock
    start = float(sys.argv[2])
    while time.time() < start:
        time.sleep(0.001)
    lock = ReviewLock.acquire(sys.argv[1])
    print("held" if lock.held else "read-only", flush=True)
    sys.stdin.read()  # keeps the lock until the test has heard every opener
""")


def test_openers_racing_for_a_free_lock_get_one_writer(tmp_path):
    folder = tmp_path / "TAKE.c3d.mocapfill"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    start = time.time() + 3.0  # they start together where the machine lets them; a late one still races the holder
    racers = [
        subprocess.Popen(
            [sys.executable, "-c", RACER, str(folder), str(start)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(5)
    ]
    try:
        results = [p.stdout.readline().strip() for p in racers]  # every answer while every opener still holds
    finally:
        for p in racers:
            p.stdin.close()
            p.wait(timeout=60)
    assert sorted(results) == ["held", "read-only", "read-only", "read-only", "read-only"], results


def test_one_process_reopening_its_take_stays_the_writer(tmp_path):
    folder = tmp_path / "TAKE.c3d.mocapfill"
    a = ReviewStore(folder, "ab" * 32)
    b = ReviewStore(folder, "ab" * 32)
    assert not a.read_only and not b.read_only
    a.close()
    code = "import sys; from mocapfill_gui.review.lock import ReviewLock; print(ReviewLock.acquire(sys.argv[1]).held)"
    env = dict(os.environ, PYTHONPATH=str(REPO))

    def other_process_gets_it() -> bool:
        out = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env)
        return out.stdout.strip() == "True"

    assert not other_process_gets_it()  # still ours while b is open
    b.close()
    assert other_process_gets_it()
