"""A review process SIGKILLed in the middle of its decisions loses none that it had made.

The child opens a copy of a real take in a folder marked read-only (so the autosave goes to
the user data folder), makes a deterministic stream of fills and decisions as fast as it can, and
reports each one after the command returned. The parent kills it mid-stream, reopens the
take and requires the restored state to equal the stream replayed up to some step at or
after the last one reported: nothing acknowledged is lost and nothing is half-written.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.session import ACCEPTED, REJECTED, Decide, History, ReviewSession, SetCandidates
from mocapfill_gui.review.store import open_session

CHILD = textwrap.dedent("""
    import sys
    from mocapfill_gui.review.store import open_session
    from mocapfill_gui.core.take import load_take
    from test_review_kill import step
    take = load_take(sys.argv[1])
    session, store, _, _ = open_session(take)
    for i in range(100000):
        step(session, i)
        print("done", i, flush=True)
""")

LINEAR = MethodRef.of("linear", Family.CLASSIC)


def step(session: ReviewSession, i: int, history: History | None = None) -> None:
    """Step i of the stream: every 5th step refills a gap (new values), the others decide."""
    h = history or History(session)
    gaps = session.gaps
    g = gaps[i % len(gaps)]
    if i < len(gaps) or i % 5 == 0:
        poses = np.full((g.frames, 3), float(i))
        h.push(SetCandidates(session, [GapFill(g, poses, LINEAR, quality=float(i))]))
    else:
        e = session.entry(g)
        want = REJECTED if e.decision == ACCEPTED else ACCEPTED
        h.push(Decide(session, [g], want))


def replay(take, sha: str, n: int) -> ReviewSession:
    from mocapfill_gui.core.gaps import find_gaps

    s = ReviewSession(str(take.path), sha, find_gaps(take.positions).gaps, take.canonical, take.n_frames, take.rate)
    for i in range(n):
        step(s, i)
    return s


def same(a: ReviewSession, b: ReviewSession) -> bool:
    for g in a.gaps:
        ea, eb = a.entry(g), b.entry(g)
        if ea.state != eb.state or (ea.candidate is None) != (eb.candidate is None):
            return False
        if ea.candidate is not None and not np.array_equal(ea.candidate.values, eb.candidate.values):
            return False
    return True


def test_sigkill_mid_stream_loses_no_acknowledged_decision(take_path, take_copy_in, tmp_path, monkeypatch):
    path = take_copy_in(take_path("01_01.c3d"), "read_only")
    path.parent.chmod(0o555)  # marked read-only (respected even by root): the autosave goes to user data
    env = dict(
        os.environ,
        MOCAPFILL_DATA_DIR=str(tmp_path / "userdata"),
        PYTHONPATH=os.pathsep.join([os.path.dirname(__file__), os.path.dirname(os.path.dirname(__file__))]),
    )
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True, env=env)
    acked = -1
    try:
        for line in proc.stdout:
            acked = int(line.split()[1])
            if acked >= 40:
                break
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    assert acked >= 40

    monkeypatch.setenv("MOCAPFILL_DATA_DIR", env["MOCAPFILL_DATA_DIR"])
    take = load_take(path)
    restored, store, count, problem = open_session(take)
    assert not problem and count == len(restored.gaps)
    assert str(store.folder).startswith(str(tmp_path / "userdata"))
    # the restored state is the stream cut at some step >= the last acknowledged one
    matches = [n for n in range(acked + 1, acked + 200) if same(restored, replay(take, restored.sha256, n))]
    assert matches, f"restored state matches no prefix of the stream after step {acked}"
    # and every candidate file the JSON names is complete (np.load succeeded above); no orphans pile up
    named = {restored.entry(g).candidate_id for g in restored.gaps}
    named |= {restored.entry(g).previous_id for g in restored.gaps if restored.entry(g).previous_id}
    on_disk = {p.stem.split("-", 2)[2] for p in store.folder.glob("cand-*.npz")}
    assert named <= on_disk and len(on_disk - named) <= 1
