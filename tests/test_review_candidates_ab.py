"""Two candidates per gap (A/B), neighbour poses stored once per solve, the prior kept with the take."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import GapFill, NeighbourTrace, PoseBlock
from mocapfill_gui.engine.fill_meta import Family, MethodRef, PriorParams, Search
from mocapfill_gui.review.session import (
    ACCEPTED,
    CANDIDATE,
    Decide,
    History,
    ReviewSession,
    SetCandidates,
    SwapCandidates,
)
from mocapfill_gui.review.store import ReviewStore

pytestmark = pytest.mark.usefixtures("isolated_data")
LINEAR, PRIOR = MethodRef.of("linear", Family.CLASSIC), MethodRef.of("prior", Family.PRIOR)


def prior_params(k: int) -> PriorParams:
    return PriorParams(k, 1.0, 30.0, 1000.0, 10.0, True, "db", 500, Search.UNIT, 1.0, True)


def make_session() -> ReviewSession:
    # three markers lost together over frames 20..49 (one of them a little longer), one elsewhere
    gaps = [Gap(0, 20, 50), Gap(1, 20, 50), Gap(2, 18, 52), Gap(3, 70, 80)]
    return ReviewSession("/nowhere/take.c3d", "a" * 64, gaps, ["M0", "M1", "M2", "M3"], 100, 120.0)


def solved_together(s: ReviewSession, value: float = 1.0, k: int = 4) -> list[GapFill]:
    """Fills of the first three gaps as one solve hands them over: windows on one pose block."""
    rng = np.random.default_rng(int(value * 10))
    n = 52 - 18
    unit = NeighbourTrace(
        18,
        ["db.c3d"],
        np.zeros((n, k), np.int32),
        rng.integers(0, 500, (n, k)).astype(np.int32),
        np.full((n, k), 1 / k, np.float32),
        rng.normal(size=(n, k, 4, 3)).astype(np.float32),
    )
    out = []
    for g in s.gaps[:3]:
        tr = unit.rows(g.start - 18, g.stop - 18)
        out.append(GapFill(g, np.full((g.frames, 3), value), PRIOR, prior_params(k), quality=value, neighbours=tr))
    return out


def test_the_gaps_of_one_solve_store_their_neighbour_poses_once(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    fills = solved_together(s)
    assert len({id(f.neighbours.block) for f in fills}) == 1
    History(s).push(SetCandidates(s, fills))
    blocks = list(tmp_path.glob("poses-*.npz"))
    assert len(blocks) == 1 and len(list(tmp_path.glob("cand-*.npz"))) == 3
    # each candidate file holds its own small tables, not the poses
    biggest = max(p.stat().st_size for p in tmp_path.glob("cand-*.npz"))
    assert biggest < blocks[0].stat().st_size / 4

    back = make_session()
    assert ReviewStore(tmp_path, s.sha256).load_into(back) == 3
    traces = [back.entry(g).candidate.neighbours for g in back.gaps[:3]]
    assert len({t.block_key for t in traces}) == 1 and traces[0].block_key  # one block, read when shown
    assert all(t.poses is None for t in traces)  # none held for a gap not on screen
    for f, t in zip(fills, traces):
        assert t.start == f.gap.start and np.array_equal(t.posed().poses, f.neighbours.poses)
        assert np.array_equal(t.frame, f.neighbours.frame)


def test_a_pose_block_goes_when_no_candidate_names_it_and_survives_a_save_during_prewrite(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    h = History(s)
    h.push(SetCandidates(s, solved_together(s, 1.0)))
    first = list(tmp_path.glob("poses-*.npz"))
    # a worker prewrites a new fill's values (and its pose block) while a decision is saved
    later = solved_together(s, 2.0)
    ids = {f.gap: store.prewrite(f) for f in later}
    h.push(Decide(s, [s.gaps[0]], ACCEPTED))
    assert len(list(tmp_path.glob("poses-*.npz"))) == 2
    h.push(SetCandidates(s, later, ids=ids))
    assert len(list(tmp_path.glob("poses-*.npz"))) == 2  # the first solve's candidates are the previous ones
    h.push(SetCandidates(s, solved_together(s, 3.0)))
    blocks = list(tmp_path.glob("poses-*.npz"))
    assert len(blocks) == 2 and first[0] not in blocks  # nothing names the first block any more


def saved_solve(folder):
    """A session autosaving into ``folder`` after one solve of three gaps; and its pose block."""
    s = make_session()
    s.autosave = ReviewStore(folder, s.sha256).save
    History(s).push(SetCandidates(s, solved_together(s)))
    return s, next(folder.glob("poses-*.npz"))


def test_a_lost_pose_block_keeps_the_fill_without_its_poses(tmp_path):
    s, block = saved_solve(tmp_path)
    block.write_bytes(b"not a zip")
    back = make_session()
    restorer = ReviewStore(tmp_path, s.sha256)
    assert restorer.load_into(back) == 3 and not restorer.problems
    c = back.entry(back.gaps[0]).candidate
    assert c.values[0, 0] == 1.0 and c.neighbours is not None and c.neighbours.posed().poses is None


def test_a_pose_block_that_does_not_fit_the_take_is_not_read(tmp_path):
    s, block = saved_solve(tmp_path)
    np.savez(block, start=np.int64(90), poses=np.zeros((34, 4, 4, 3), np.float32))  # runs past the take's end
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    assert back.entry(back.gaps[0]).candidate.neighbours.posed().poses is None


def test_refill_keeps_the_previous_candidate_and_switching_is_undoable(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    h = History(s)
    g = s.gaps[3]
    a = GapFill(g, np.full((g.frames, 3), 1.0), LINEAR, quality=3.0)
    b = GapFill(g, np.full((g.frames, 3), 2.0), PRIOR, prior_params(8), quality=2.0)
    h.push(SetCandidates(s, [a]))
    assert s.entry(g).previous is None
    with pytest.raises(ValueError, match="no second candidate"):
        SwapCandidates(s, [g])
    h.push(SetCandidates(s, [b]))
    assert s.entry(g).candidate is b and s.entry(g).previous is a
    h.push(Decide(s, [g], ACCEPTED))
    swap = SwapCandidates(s, [g])
    assert "other candidate (linear)" in swap.text
    h.push(swap)
    # the decision concerned the candidate it was made on: switching asks for a new one
    assert s.entry(g).candidate is a and s.entry(g).previous is b and s.state(g) == CANDIDATE
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    e = back.entry(g)
    assert e.candidate.method == "linear" and e.previous.method == "prior" and e.previous.params == prior_params(8)
    assert e.previous_id == s.entry(g).previous_id
    h.undo()
    assert s.entry(g).candidate is b and s.state(g) == ACCEPTED
    h.undo()
    h.undo()  # back before the refill: one candidate, nothing to compare with
    assert s.entry(g).candidate is a and s.entry(g).previous is None


def test_a_fill_replacing_its_own_result_keeps_the_candidate_from_before_it():
    s = make_session()
    h = History(s)
    g = s.gaps[3]
    old, quick, better = (
        GapFill(g, np.full((g.frames, 3), v), MethodRef.of(m, f))
        for v, m, f in ((1.0, "linear", Family.CLASSIC), (2, "rigid", Family.CLASSIC), (3, "prior", Family.PRIOR))
    )
    h.push(SetCandidates(s, [old]))
    h.push(SetCandidates(s, [quick]))
    h.push(SetCandidates(s, [better], keep_previous=True))  # the same fill, refined
    assert s.entry(g).candidate is better and s.entry(g).previous is old


def test_the_prior_chosen_for_a_take_is_saved_with_its_review(tmp_path):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    s.set_prior_choice(["/db/cmu_prior"], [("L_WRA", "LWRA")])
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    assert back.prior_choice == {"paths": ["/db/cmu_prior"], "label_map": [["L_WRA", "LWRA"]]}
    s.set_prior_choice(None)
    back = make_session()
    ReviewStore(tmp_path, s.sha256).load_into(back)
    assert back.prior_choice is None


@pytest.mark.parametrize("bad", [{"paths": "x"}, {"paths": [1]}, {"paths": ["a"], "label_map": [["a"]]}, [], 3])
def test_a_damaged_prior_record_is_said_and_not_used(tmp_path, bad):
    s = make_session()
    store = ReviewStore(tmp_path, s.sha256)
    s.autosave = store.save
    s.set_prior_choice(["/db/cmu_prior"])
    doc = json.loads(store.json_path.read_text())
    doc["prior"] = bad
    store.json_path.write_text(json.dumps(doc))
    back = make_session()
    restorer = ReviewStore(tmp_path, s.sha256)
    restorer.load_into(back)
    assert back.prior_choice is None and any("prior remembered" in p for p in restorer.problems)


def test_a_block_of_its_own_for_a_trace_made_alone():
    poses = np.zeros((5, 2, 3, 3), np.float32)
    t = NeighbourTrace(7, ["a"], np.zeros((5, 2), np.int32), np.zeros((5, 2), np.int32), np.ones((5, 2)), poses)
    assert isinstance(t.block, PoseBlock) and t.block.start == 7 and t.block.poses is poses
    part = t.rows(1, 3)
    assert part.block is t.block and part.start == 8 and np.shares_memory(part.poses, poses)


@pytest.mark.slow
def test_a_prior_fill_of_a_body_part_hands_over_one_pose_block(tmp_path, monkeypatch):
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.demo import make_demo
    from mocapfill_gui.demo.files import ARM_GAP
    from mocapfill_gui.engine.api import FillContext, FillOptions
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.review.store import open_session

    demo = make_demo(tmp_path / "demo")
    take = load_take(demo.take)
    session, store, _, _ = open_session(take)
    try:
        arms = [g for g in session.gaps if take.canonical[g.marker] in ARM_GAP[0]]
        opts = FillOptions(method="prior", prior=[str(p) for p in demo.prior])
        fills = fill_gaps(FillContext.from_take(take), arms, opts)
        assert len(fills) == 10 and all(isinstance(f, GapFill) for f in fills)
        # one block per set of neighbours named (an arm on its own search has its own, the parts
        # on the whole-pose search share one), not per gap
        blocks = {f.neighbours.block.key: f.neighbours.block.poses.nbytes for f in fills}
        assert len(blocks) == len({f.params.part for f in fills}) < len(fills)
        ids = {f.gap: store.prewrite(f) for f in fills}
        History(session).push(SetCandidates(session, fills, ids=ids))
        assert len(list(store.folder.glob("poses-*.npz"))) == len(blocks)
        total = sum(p.stat().st_size for p in store.folder.iterdir())
        assert total < sum(blocks.values()) + 0.5 * max(blocks.values())  # not ten copies
    finally:
        store.close()
