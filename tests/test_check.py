"""The check stage on real takes: swaps, spikes and fragments found with their frames, their fixes exact."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mocapfill_gui.core.edits import apply_edits
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext
from mocapfill_gui.engine.check import Finding, Kind, check_take, hand_cut


@pytest.fixture(scope="module")
def acrobat(request):
    from conftest import TAKES, data_file

    return FillContext.from_take(load_take(data_file(TAKES, "85_02.c3d")))


def _fixed(ctx: FillContext, finding: Finding) -> np.ndarray:
    n, m = ctx.positions.shape[:2]
    pos, _, _ = apply_edits(ctx.positions, np.zeros((n, m), np.float32), np.zeros((n, m), np.uint8), [finding.edit])
    return pos


def test_a_clean_take_has_no_findings(acrobat):
    assert check_take(acrobat) == []


def test_a_swap_is_found_over_its_frames_and_swapping_back_restores_the_take(acrobat):
    a, b = acrobat.labels.index("LKNE"), acrobat.labels.index("LTHI")
    pos = acrobat.positions.copy()
    pos[300:347, [a, b]] = acrobat.positions[300:347, [b, a]]
    found = check_take(replace(acrobat, positions=pos))
    assert [(f.kind, f.markers, f.start, f.stop) for f in found] == [(Kind.SWAP, (min(a, b), max(a, b)), 300, 347)]
    f = found[0]
    assert f.fix == "swap back" and f.confidence > 0.9 and "LKNE" in f.basis and "mends their ties" in f.basis
    np.testing.assert_array_equal(_fixed(replace(acrobat, positions=pos), f), acrobat.positions)


def test_a_swap_among_four_markers_of_one_segment_names_the_two_that_swapped(acrobat):
    """A head's four markers form a rectangle: exchanging the other pair mends as many ties, but
    only the pair that swapped jumps at the ends."""
    a, b = acrobat.labels.index("LFHD"), acrobat.labels.index("RFHD")
    pos = acrobat.positions.copy()
    pos[100:160, [a, b]] = acrobat.positions[100:160, [b, a]]
    found = check_take(replace(acrobat, positions=pos))
    assert [(f.markers, f.start, f.stop) for f in found] == [((min(a, b), max(a, b)), 100, 160)]


def test_a_spike_is_cut_over_exactly_its_frames(acrobat):
    m = acrobat.labels.index("RELB")
    pos = acrobat.positions.copy()
    pos[410:412, m] += np.array([0.0, 25.0, -30.0])
    found = check_take(replace(acrobat, positions=pos))
    assert [(f.kind, f.markers, f.start, f.stop) for f in found] == [(Kind.SPIKE, (m,), 410, 412)]
    f = found[0]
    assert f.fix == "cut" and "39 mm" in f.basis
    cut = _fixed(replace(acrobat, positions=pos), f)
    assert np.isnan(cut[410:412, m]).all() and np.array_equal(np.isnan(cut).sum(), 6)


def test_a_fast_motion_is_no_spike(acrobat):
    """85_02's feet hit the floor at 14 mm per frame squared; their ties stay whole."""
    feet = [acrobat.labels.index(x) for x in ("LTOE", "RTOE", "LMT5", "RMT5")]
    acc = np.linalg.norm(np.diff(acrobat.positions[:, feet], 2, axis=0), axis=2)
    assert np.nanmax(acc) > 12
    assert not [f for f in check_take(acrobat) if f.kind == Kind.SPIKE]


def test_an_unlabelled_fragment_in_a_gap_is_that_marker_and_a_near_ghost_is_not(acrobat):
    m, ghost = acrobat.labels.index("LWRA"), acrobat.labels.index("LWRB")
    n, count = acrobat.positions.shape[:2]
    pos = np.concatenate([acrobat.positions, np.full((n, 2, 3), np.nan)], axis=1)
    pos[350:470, count] = acrobat.positions[350:470, m]  # *1: the marker itself
    pos[350:470, count + 1] = acrobat.positions[350:470, ghost]  # *2: its neighbour 5 cm away
    pos[348:472, m] = np.nan  # two frames at each end lost from both
    ctx = replace(
        acrobat,
        positions=pos,
        labels=[*acrobat.labels, "*1", "*2"],
        subjects=(*acrobat.subjects, "", ""),
        names=(*acrobat.names, "*1", "*2"),
    )
    found = check_take(ctx)
    assert [(f.kind, f.markers, f.start, f.stop) for f in found] == [(Kind.FRAGMENT, (count, m), 350, 470)]
    f = found[0]
    assert f.fills(Gap(m, 348, 472)) and not f.fills(Gap(m, 360, 472))
    fixed = _fixed(ctx, f)
    np.testing.assert_array_equal(fixed[350:470, m], acrobat.positions[350:470, m])
    assert np.isnan(fixed[:, count]).all()  # the fragment's samples moved, not copied
    assert "*1" in f.basis and "LWRA" in f.basis


def test_duplicates_of_labelled_markers_running_through_the_take_are_no_fragments(take_path):
    """HDM05's *0 *1 *2 repeat LFHD, CLAV and LFWT over the whole take: they fill no gap."""
    ctx = FillContext.from_take(load_take(take_path("HDM_mm_01-02_03_120.c3d")))
    assert [ctx.labels[i] for i in range(ctx.n_markers) if ctx.labels[i].startswith("*")] == ["*0", "*1", "*2"]
    assert check_take(ctx, kinds=("fragment",)) == []


def test_each_actor_is_checked_on_its_own_ties(two_actors):
    """Ben's and Anna's hands meet; a swap between Ben's wrist markers is Ben's, none is Anna's."""
    path, _, _ = two_actors
    ctx = FillContext.from_take(load_take(path))
    a, b = ctx.names.index("Ben:RWRA"), ctx.names.index("Ben:RWRB")
    pos = ctx.positions.copy()
    pos[700:760, [a, b]] = ctx.positions[700:760, [b, a]]
    swaps = [f for f in check_take(replace(ctx, positions=pos)) if f.kind == Kind.SWAP]
    assert [(f.markers, f.start, f.stop) for f in swaps] == [((a, b), 700, 760)]


def test_findings_keep_their_record():
    f = Finding(Kind.SWAP, 10, 70, (3, 4), 0.93, "exchanging A and B ...", 412.5)
    assert Finding.from_record(f.to_record()) == replace(f, confidence=0.93, score=412.5)
    cut = hand_cut((7, 2, 7), 5, 9)
    assert cut.markers == (2, 7) and cut.kind == Kind.HAND_CUT and cut.edit.kind == "cut"
    for bad in ({"kind": "swap"}, {"kind": "nonsense", "start": 1, "stop": 2, "markers": [1]}, [], None):
        with pytest.raises(ValueError):
            Finding.from_record(bad)
    with pytest.raises(ValueError):
        Finding.from_record({**f.to_record(), "confidence": 3})
