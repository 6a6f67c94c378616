"""The review store under threads: fill workers prewrite candidates (and the pose blocks they share)
while the GUI thread decides and autosaves, and saves may come from any thread. Every record
named by the last save is restored whole: its values, its previous candidate and its poses."""

from __future__ import annotations

import pathlib
import queue
import sys
import threading

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import GapFill, NeighbourTrace, PoseBlock
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.session import ACCEPTED, Decide, History, ReviewSession, SetCandidates
from mocapfill_gui.review.store import ReviewStore

SHA = "c" * 64
MARKERS, FRAMES, K = 6, 400, 2
GAPS = [Gap(m, s, s + 6) for m in range(MARKERS) for s in range(10, 390, 20)]
PRIOR = MethodRef.of("prior", Family.PRIOR)


def new_session() -> ReviewSession:
    return ReviewSession("/nowhere/take.c3d", SHA, GAPS, [f"M{i}" for i in range(MARKERS)], FRAMES, 100.0)


def block(start: int, n: int, tag: float) -> PoseBlock:
    return PoseBlock(start, np.full((n, K, MARKERS, 3), tag, np.float32))


def candidate(gap: Gap, tag: float, pose_block: PoseBlock) -> GapFill:
    """A prior-like fill whose every value is ``tag`` and whose neighbour trace rests on ``pose_block``."""
    n = gap.frames
    trace = NeighbourTrace(gap.start, ["db.c3d"], np.zeros((n, K), np.int32), np.arange(n * K, dtype=np.int32)
                           .reshape(n, K), np.full((n, K), 0.5, np.float32), block=pose_block)  # fmt: skip
    return GapFill(gap, np.full((n, 3), tag), PRIOR, None, (), 1.0, "test", None, trace)


def restored(folder) -> ReviewSession:
    back = new_session()
    store = ReviewStore(folder, SHA)
    try:
        store.load_into(back)
        assert not store.problems, store.problems[:3]
    finally:
        store.close()
    return back


def assert_whole(saved: ReviewSession, back: ReviewSession) -> None:
    for g in GAPS:
        a, b = saved.entries[g], back.entries[g]
        assert b.decision == a.decision, g
        for mine, theirs in ((a.candidate, b.candidate), (a.previous, b.previous)):
            assert (mine is None) == (theirs is None), g
            if mine is None:
                continue
            np.testing.assert_array_equal(theirs.values, mine.values)
            assert theirs.neighbours is not None and theirs.neighbours.posing is not None, f"{g}: its poses were lost"
            np.testing.assert_array_equal(theirs.neighbours.posed().poses, mine.neighbours.posed().poses)


@pytest.fixture
def busy_interpreter():
    """Threads switch after every few bytecodes, so unguarded check-then-act windows are hit."""
    before = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(before)


def _on_disk_for(store: ReviewStore, session: ReviewSession) -> list[str]:
    """What the session names that is not on disk: candidate files and pose blocks."""
    missing = []
    for g, e in session.entries.items():
        for cid, c in ((e.candidate_id, e.candidate), (e.previous_id, e.previous)):
            if c is None:
                continue
            if not store._cand_path(cid).exists():
                missing.append(f"{g.key}: candidate {cid}")
            if not store._block_path(c.neighbours.block_key).exists():
                missing.append(f"{g.key}: pose block {c.neighbours.block_key}")
    return missing


@pytest.mark.slow
def test_workers_prewriting_while_the_gui_thread_saves_lose_and_garble_nothing(tmp_path, busy_interpreter):
    """Each gap is refilled round after round; its two pose blocks alternate, so the block a save
    sweeps is the one a worker is about to reuse. After every save, everything the session names
    is on disk; at the end the review restores whole."""
    store = ReviewStore(tmp_path, SHA)
    session = new_session()
    session.autosave = store.save
    history = History(session)
    ready: queue.Queue = queue.Queue(maxsize=4)
    blocks = {g: (block(0, FRAMES, 1.0), block(0, FRAMES, 2.0)) for g in GAPS}
    rounds = 6

    def worker(w: int) -> None:
        for g in GAPS[w::4]:
            for r in range(rounds):
                c = candidate(g, 1000.0 * w + 10.0 * r + g.start, blocks[g][r % 2])
                ready.put((c, store.prewrite(c)))
        ready.put(None)

    workers = [threading.Thread(target=worker, args=(w,)) for w in range(4)]
    for t in workers:
        t.start()
    finished, lost = 0, []
    while finished < len(workers):
        item = ready.get(timeout=60)
        if item is None:
            finished += 1
            continue
        c, cid = item  # the GUI thread: take it in (the one it replaces is dropped), sometimes accept
        history.push(SetCandidates(session, [c], ids={c.gap: cid}, keep_previous=True))
        if c.values[0, 0] % 20 == 0:
            history.push(Decide(session, [c.gap], ACCEPTED))
        lost += _on_disk_for(store, session)
    for t in workers:
        t.join(60)
    store.close()
    assert not lost, lost[:5]
    assert_whole(session, restored(tmp_path))


class _Contention:
    """The store's lock, telling when some thread has to wait for it."""

    def __init__(self, lock):
        self._lock = lock
        self.waiting = threading.Event()

    def __enter__(self):
        if not self._lock.acquire(blocking=False):
            self.waiting.set()
            self._lock.acquire()
        return self

    def __exit__(self, *exc):
        self._lock.release()
        return False


def test_a_pose_block_swept_while_a_worker_reuses_it_is_written_again(tmp_path, monkeypatch):
    """The save's sweep decides a pose block is unused and removes it; a worker prewriting a
    candidate on that block at that moment must end up with the block on disk."""
    store = ReviewStore(tmp_path, SHA)
    guard = _Contention(store._lock)
    store._lock = guard  # type: ignore[assignment]
    session = new_session()
    session.autosave = store.save
    history = History(session)
    shared = block(0, FRAMES, 7.0)
    g0, g1 = GAPS[0], GAPS[1]
    first = candidate(g0, 1.0, shared)
    history.push(SetCandidates(session, [first], ids={g0: store.prewrite(first)}))  # saved: names the block
    session.autosave = None
    other = candidate(g0, 2.0, block(0, FRAMES, 8.0))
    history.push(SetCandidates(session, [other], ids={g0: store.prewrite(other)}, keep_previous=True))
    path = tmp_path / f"{store.block_prefix}{shared.key}.npz"
    assert path.exists()  # nothing names the block now, and the next save sweeps it
    late = candidate(g1, 3.0, shared)
    late_id: list[str] = []
    real_unlink = pathlib.Path.unlink

    def unlink(self, missing_ok=False):
        if self == path and not late_id:
            guard.waiting.clear()
            t = threading.Thread(target=lambda: late_id.append(store.prewrite(late)))
            t.start()
            while t.is_alive() and not guard.waiting.wait(0.01):
                pass  # the worker either finished or waits for the lock the sweep holds
            real_unlink(self, missing_ok=missing_ok)
            unlink.worker = t  # type: ignore[attr-defined]
            return None
        return real_unlink(self, missing_ok=missing_ok)

    monkeypatch.setattr(pathlib.Path, "unlink", unlink)
    store.save(session)  # sweeps the shared block
    unlink.worker.join(20)  # type: ignore[attr-defined]
    monkeypatch.setattr(pathlib.Path, "unlink", real_unlink)
    session.autosave = store.save
    history.push(SetCandidates(session, [late], ids={g1: late_id[0]}))
    store.close()
    back = restored(tmp_path)
    assert back.entries[g1].candidate is not None
    assert back.entries[g1].candidate.neighbours.posing is not None, "the reused pose block was swept away"
