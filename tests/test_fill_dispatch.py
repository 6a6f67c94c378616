"""The common entry point: refusals that apply to every method, and one outcome per gap."""

from __future__ import annotations

import pytest

from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.engine.api import FillContext, FillOptions, Unfillable
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.registry import METHODS, method


@pytest.mark.parametrize("name", list(METHODS))
def test_a_marker_seen_for_a_moment_is_not_carried_through_a_long_gap(shared_take, name):
    """01_01's RBAC-1 is seen in 8 frames, then missing for 2623: no method may invent that."""
    take = shared_take("01_01.c3d")
    gaps = [g for g in find_gaps(take.positions).gaps if take.canonical[g.marker] == "RBAC-1" and g.frames > 1000]
    (out,) = fill_gaps(FillContext.from_take(take), gaps, FillOptions(method=name))
    assert isinstance(out, Unfillable) and "seen in only 8 frames" in out.reason


def test_max_gap_refuses_longer_gaps_only(shared_take):
    take = shared_take("01_01.c3d")
    gaps = find_gaps(take.positions).gaps
    outs = fill_gaps(FillContext.from_take(take), gaps, FillOptions(method="linear", max_gap_s=0.5))
    assert [o.gap for o in outs] == gaps
    for o in outs:
        if o.gap.frames / take.rate > 0.5:
            assert isinstance(o, Unfillable) and "--max-gap 0.5 s" in o.reason


def test_max_gap_in_frames_refuses_gaps_of_more_frames_only(shared_take):
    take = shared_take("01_01.c3d")
    gaps = find_gaps(take.positions).gaps
    limit = sorted(g.frames for g in gaps)[len(gaps) // 2]
    outs = fill_gaps(FillContext.from_take(take), gaps, FillOptions(method="linear", max_gap_frames=limit))
    refused = [o for o in outs if isinstance(o, Unfillable) and f"--max-gap {limit}f" in o.reason]
    assert {o.gap for o in refused} == {g for g in gaps if g.frames > limit} != set()


def test_unknown_method_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown fill method 'magic'"):
        method("magic")
