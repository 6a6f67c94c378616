"""ReviewSession commands, undo/redo, and the autosave (round trip, atomicity, location)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from helpers import write_with_gaps
from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill, NeighbourTrace
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.fill_meta import Family, LinearParams, MethodRef, PriorParams, Search
from mocapfill_gui.review.ranges import accept_better_than
from mocapfill_gui.review.session import (
    ACCEPTED,
    CANDIDATE,
    REJECTED,
    UNFILLED,
    Decide,
    History,
    ReviewSession,
    SetCandidates,
    TakeBack,
    snapshot,
)
from mocapfill_gui.review.store import ReviewStore, atomic_write, open_session, sidecar_folder
from timings import record

pytestmark = pytest.mark.usefixtures("isolated_data")
LINEAR, PRIOR = MethodRef.of("linear", Family.CLASSIC), MethodRef.of("prior", Family.PRIOR)


def make_session(n_gaps=4) -> ReviewSession:
    gaps = [Gap(m, 10 * m, 10 * m + 5) for m in range(n_gaps)]
    return ReviewSession("/nowhere/take.c3d", "f" * 64, gaps, [f"M{i}" for i in range(n_gaps)], 100, 120.0)


def fill(gap: Gap, value: float, quality=None, neighbours=None) -> GapFill:
    params = LinearParams(gap.start - 1, gap.stop)
    return GapFill(gap, np.full((gap.frames, 3), value), LINEAR, params, quality=quality, neighbours=neighbours)


def test_commands_do_and_undo_restore_every_field():
    s = make_session()
    h = History(s)
    g0, g1 = s.gaps[:2]
    h.push(SetCandidates(s, [fill(g0, 1.0, 0.5), fill(g1, 2.0, 9.0)]))
    assert s.state(g0) == s.state(g1) == CANDIDATE
    h.push(Decide(s, [g0], ACCEPTED))
    h.push(Decide(s, [g1], REJECTED))
    assert (s.state(g0), s.state(g1)) == (ACCEPTED, REJECTED)
    assert list(s.accepted_fills()) == [g0]
    # refill g0 with changed parameters: a new candidate, decision cleared
    h.push(SetCandidates(s, [fill(g0, 7.0)]))
    assert s.state(g0) == CANDIDATE and s.entry(g0).candidate.values[0, 0] == 7.0
    assert h.undo()
    assert s.state(g0) == ACCEPTED and s.entry(g0).candidate.values[0, 0] == 1.0
    assert h.undo() and h.undo()
    assert (s.state(g0), s.state(g1)) == (CANDIDATE, CANDIDATE)
    assert h.undo()
    assert s.counts() == {UNFILLED: 4, CANDIDATE: 0, ACCEPTED: 0, REJECTED: 0}
    assert not h.undo()
    assert h.redo() and h.redo()
    assert s.state(g0) == ACCEPTED and s.entry(g0).candidate.values[0, 0] == 1.0


def test_decide_refuses_what_cannot_be_done():
    s = make_session()
    with pytest.raises(ValueError, match="nothing to accept"):
        Decide(s, [s.gaps[0]], ACCEPTED)  # no candidate yet
    Decide(s, [s.gaps[0]], REJECTED)  # rejecting an unfilled gap (leave it missing) is allowed
    with pytest.raises(ValueError):
        Decide(s, [s.gaps[0]], "maybe")


def test_accept_better_than_takes_only_waiting_good_candidates():
    s = make_session()
    h = History(s)
    a, b, c, d = s.gaps
    h.push(SetCandidates(s, [fill(a, 0, 1.0), fill(b, 0, 6.0), fill(c, 0, None), fill(d, 0, 0.5)]))
    h.push(Decide(s, [d], REJECTED))
    h.push(accept_better_than(s, 5.0))
    assert [g for g in s.gaps if s.state(g) == ACCEPTED] == [a]
    assert s.state(d) == REJECTED


def test_listeners_hear_changed_gaps_and_autosave_runs_first():
    s = make_session()
    order = []
    s.autosave = lambda sess: order.append("save")
    s.listeners.append(lambda gaps: order.append(tuple(gaps)))
    s.execute(SetCandidates(s, [fill(s.gaps[2], 1.0)]))
    assert order == ["save", (s.gaps[2],)]


def test_autosave_round_trip_restores_values_states_and_neighbours(tmp_path):
    s = make_session()
    s.take_path = str(tmp_path / "take.c3d")
    store = ReviewStore(tmp_path / "side", s.sha256)
    s.autosave = store.save
    h = History(s)
    poses = np.random.default_rng(1).normal(size=(5, 2, 4, 3)).astype(np.float32)
    trace = NeighbourTrace(
        0,
        ["a.c3d", "b.c3d"],
        np.zeros((5, 2), np.int32),
        np.arange(10, dtype=np.int32).reshape(5, 2),
        np.full((5, 2), 0.5, np.float32),
        poses,
    )
    vals = np.random.default_rng(2).normal(size=(5, 3))
    params = PriorParams(np.int64(2), 0.5, 30.0, 1000.0, 10.0, True, "db", np.int64(900), Search.UNIT, 1.5, True)
    f0 = GapFill(s.gaps[0], vals, PRIOR, params, ("LELB",), 1.25, "held-out", np.ones(5), trace, "grp1")
    h.push(SetCandidates(s, [f0, fill(s.gaps[1], 3.0, 2.0)]))
    h.push(Decide(s, [s.gaps[0]], ACCEPTED))
    h.push(Decide(s, [s.gaps[2]], REJECTED))

    back = make_session()
    assert ReviewStore(tmp_path / "side", s.sha256).load_into(back) == 3
    e = back.entry(back.gaps[0])
    assert e.state == ACCEPTED and np.array_equal(e.candidate.values, vals)
    assert e.candidate.params == PriorParams(2, 0.5, 30.0, 1000.0, 10.0, True, "db", 900, Search.UNIT, 1.5, True)
    assert e.candidate.ref == PRIOR and e.candidate.donors == ("LELB",) and e.candidate.group == "grp1"
    assert e.candidate.quality == 1.25 and e.candidate.quality_basis == "held-out"
    assert np.array_equal(e.candidate.neighbours.posed().poses, poses) and e.candidate.neighbours.sources == [
        "a.c3d",
        "b.c3d",
    ]
    assert back.state(back.gaps[1]) == CANDIDATE and back.state(back.gaps[2]) == REJECTED
    assert back.state(back.gaps[3]) == UNFILLED


def test_decisions_rewrite_only_the_json_and_replaced_candidates_are_removed(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    h = History(s)
    h.push(SetCandidates(s, [fill(s.gaps[0], 1.0)]))
    files = sorted(tmp_path.glob("cand-*.npz"))
    assert len(files) == 1
    mtime = files[0].stat().st_mtime_ns
    h.push(Decide(s, [s.gaps[0]], ACCEPTED))
    assert files[0].stat().st_mtime_ns == mtime
    h.push(SetCandidates(s, [fill(s.gaps[0], 2.0)]))  # the replaced candidate stays, to compare with
    assert len(list(tmp_path.glob("cand-*.npz"))) == 2 and files[0].exists()
    h.push(SetCandidates(s, [fill(s.gaps[0], 3.0)]))  # one previous candidate is kept, not every one
    assert len(list(tmp_path.glob("cand-*.npz"))) == 2 and not files[0].exists()
    h.undo()
    h.undo()  # the first candidate comes back from memory and is written again
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    assert back.state(back.gaps[0]) == ACCEPTED and back.entry(back.gaps[0]).candidate.values[0, 0] == 1.0


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    p = tmp_path / "review.json"
    atomic_write(p, b'{"old": true}')

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write(p, b'{"new": true}')
    assert json.loads(p.read_text()) == {"old": True}
    assert [q.name for q in tmp_path.iterdir()] == ["review.json"]  # no temp file left behind


def test_damaged_autosave_is_reported_not_silently_used(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    store.json_path.write_text("{ not json")
    with pytest.raises(ValueError, match="cannot be read"):
        store.load_into(s)


def test_read_only_take_folder_falls_back_to_user_data_keyed_by_path_and_content(take_path, take_copy_in, tmp_path):
    real = take_copy_in(take_path("01_01.c3d"), "read_only")
    real.parent.chmod(0o555)  # marked read-only: respected even by root, whom the OS lets write
    a = sidecar_folder(real, "a" * 64)
    b = sidecar_folder(real, "b" * 64)
    assert a.parent == tmp_path / "userdata" / "reviews" and a != b
    writable = tmp_path / "takes"
    writable.mkdir()
    assert sidecar_folder(writable / "x.c3d", "a" * 64) == writable / "x.c3d.mocapfill"


def test_real_take_fill_accept_and_reopen(shared_take, tmp_path):
    real = shared_take("01_01.c3d")
    cuts = [
        (real.canonical.index(lab), a, b)
        for lab, a, b in [("LELB", 600, 720), ("RKNE", 1000, 1030), ("LFHD", 2000, 2010)]
    ]
    (tmp_path / "cut").mkdir()
    take = load_take(write_with_gaps(real, cuts, tmp_path / "cut" / "01_01_cut.c3d"))
    session, store, restored, problem = open_session(take)
    assert restored == 0 and not problem
    assert store.folder == tmp_path / "cut" / "01_01_cut.c3d.mocapfill"
    assert session.gaps == find_gaps(take.positions).gaps
    inner = [g for g in session.gaps if g.start > 0 and g.stop < take.n_frames]
    gaps = sorted(inner, key=lambda g: g.frames)[:3]
    outcomes = fill_gaps(FillContext.from_take(take), gaps, FillOptions(method="linear"))
    assert all(isinstance(o, GapFill) for o in outcomes), outcomes
    h = History(session)
    h.push(SetCandidates(session, [o for o in outcomes if isinstance(o, GapFill)]))
    h.push(Decide(session, gaps[:2], ACCEPTED))
    h.push(Decide(session, gaps[2:], REJECTED))
    again, _, restored, _ = open_session(take)
    assert restored == 3
    for g in gaps:
        assert again.state(g) == session.state(g)
        assert np.array_equal(again.entry(g).candidate.values, session.entry(g).candidate.values)


def test_prewritten_candidates_survive_a_save_in_between_and_are_not_rewritten(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    h = History(s)
    f = fill(s.gaps[1], 4.0)
    cid = store.prewrite(f)  # in the GUI this runs in the fill worker
    path = next(tmp_path.glob(f"cand-*{cid}.npz"))
    h.push(Decide(s, [s.gaps[0]], REJECTED))  # a save before the candidate's command
    assert path.exists()
    mtime = path.stat().st_mtime_ns
    h.push(SetCandidates(s, [f], ids={f.gap: cid}))
    assert s.entry(f.gap).candidate_id == cid and path.stat().st_mtime_ns == mtime
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    assert back.entry(back.gaps[1]).candidate.values[0, 0] == 4.0


def test_one_damaged_candidate_file_loses_only_that_gap(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    h = History(s)
    h.push(SetCandidates(s, [fill(s.gaps[0], 1.0), fill(s.gaps[1], 2.0)]))
    h.push(Decide(s, s.gaps[:2], ACCEPTED))
    h.push(Decide(s, [s.gaps[3]], REJECTED))
    broken = tmp_path / f"{store.prefix}{s.entry(s.gaps[1]).candidate_id}.npz"
    broken.write_bytes(b"not a zip file")
    back = make_session()
    again = ReviewStore(tmp_path, s.sha256)
    again.load_into(back)
    assert len(again.problems) == 1 and "1:10:15" in again.problems[0]
    assert back.state(back.gaps[0]) == ACCEPTED and back.state(back.gaps[1]) == UNFILLED
    assert back.state(back.gaps[3]) == REJECTED


@pytest.mark.slow
def test_leftovers_of_a_killed_run_are_swept_once_and_decisions_on_many_gaps_save_fast(tmp_path):
    import time

    gaps = [Gap(m, 400 * a, 400 * a + 50) for m in range(100) for a in range(30)]  # 3,000 gaps
    s = ReviewSession("/nowhere/big.c3d", "e" * 64, gaps, [f"M{i}" for i in range(100)], 12_000, 120.0)
    store = ReviewStore(tmp_path, s.sha256)
    orphan = tmp_path / f"{store.prefix}0123456789abcdef.npz"  # written by a run killed before its JSON
    np.savez(orphan, values=np.zeros((1, 3)))
    s.autosave = store.save
    h = History(s)
    h.push(SetCandidates(s, [GapFill(g, np.zeros((g.frames, 3)), LINEAR, quality=1.0) for g in gaps]))
    assert not orphan.exists() and len(list(tmp_path.glob("cand-*.npz"))) == len(gaps)
    t0 = time.perf_counter()
    h.push(Decide(s, gaps[:1], ACCEPTED))
    record("autosave", decision_3000_gaps_s=time.perf_counter() - t0)
    h.push(SetCandidates(s, [fill(gaps[1], 3.0)]))  # the replaced candidate stays as the previous one
    assert len(list(tmp_path.glob("cand-*.npz"))) == len(gaps) + 1
    h.push(SetCandidates(s, [fill(gaps[1], 3.0)]))  # the one it replaced goes, without a listing
    assert len(list(tmp_path.glob("cand-*.npz"))) == len(gaps) + 1
    back = ReviewSession(s.take_path, s.sha256, gaps, s.labels, s.n_frames, s.rate)
    assert ReviewStore(tmp_path, s.sha256).load_into(back) == len(gaps)
    assert back.state(gaps[0]) == ACCEPTED and back.entry(gaps[1]).candidate.values[0, 0] == 3.0


def test_groups_of_gaps_that_vanished_together_and_one_quality_figure():
    arm = [Gap(m, 100, 220) for m in range(3)]
    alone = Gap(3, 400, 410)
    s = ReviewSession("/nowhere/take.c3d", "f" * 64, [*arm, alone], ["A", "B", "C", "D"], 1000, 120.0)
    assert s.group_of(arm[1]) == tuple(arm) and s.group_of(alone) == (alone,)
    assert s.with_groups([arm[2], alone]) == [*arm, alone]
    h = History(s)
    h.push(SetCandidates(s, [fill(arm[0], 1.0, 3.0), fill(arm[1], 1.0, 4.0)]))
    assert s.group_quality(arm) is None  # a member without a candidate: no figure yet
    h.push(SetCandidates(s, [fill(arm[2], 1.0, 12.0)]))
    assert s.group_quality(arm) == pytest.approx(np.sqrt((9 + 16 + 144) / 3))


def test_take_back_restores_a_snapshot_and_is_undoable():
    s = make_session()
    h = History(s)
    g0, g1 = s.gaps[:2]
    h.push(SetCandidates(s, [fill(g0, 1.0, 0.5)]))
    before = snapshot(s, [g0, g1])
    h.push(SetCandidates(s, [fill(g0, 2.0), fill(g1, 3.0)]))
    h.push(TakeBack(s, before))
    assert s.entry(g0).candidate.values[0, 0] == 1.0 and s.state(g1) == UNFILLED
    h.undo()
    assert s.entry(g0).candidate.values[0, 0] == 2.0 and s.state(g1) == CANDIDATE
