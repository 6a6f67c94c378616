"""Poses left for later (``FillOptions.pose_later``) are made once per solve when several traces
on the same block are posed with one record of the blocks made (auto's hand-overs do that)."""

from __future__ import annotations

import numpy as np

from mocapfill_gui.engine.api import NeighbourTrace, PoseBlock

K = 4


class CountedPoses:
    """A solve's poses, made (and counted) on each call, as the prior's ``LaterPoses`` are."""

    key = "solve-1"

    def __init__(self, frames: int):
        self.frames, self.calls = frames, 0

    def __call__(self) -> PoseBlock:
        self.calls += 1
        return PoseBlock(10, np.full((self.frames, K, 2, 3), float(self.calls), np.float32), self.key)


def _trace(posing: CountedPoses, frames: int) -> NeighbourTrace:
    idx = np.zeros((frames, K), np.int32)
    return NeighbourTrace(10, ["db.c3d"], idx, idx, np.full((frames, K), 0.25, np.float32), posing=posing)


def test_traces_of_one_solve_posed_with_a_record_make_its_block_once():
    posing = CountedPoses(8)
    whole = _trace(posing, 8)
    first, second = whole.rows(0, 3), whole.rows(3, 8)
    made: dict[str, PoseBlock] = {}
    a, b, again = first.posed(made), second.posed(made), first.posed(made)
    assert posing.calls == 1 and set(made) == {"solve-1"}
    assert a.block is b.block is again.block and a.posing is None
    assert np.array_equal(a.poses, made["solve-1"].poses[0:3]) and np.array_equal(b.poses, made["solve-1"].poses[3:8])
    first.posed()  # without a record: made again, as the view does for the gap it shows
    assert posing.calls == 2 and first.posing is posing  # the trace posed from stays without poses
