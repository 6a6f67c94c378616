"""Sticks of the 3-D view: the CMU figure by label, else markers at constant distance."""

from __future__ import annotations

import numpy as np

from conftest import VENDORS
from mocapfill_gui.core.skeleton import CMU_MARKERS, CMU_STICKS, cmu_sticks, rigid_sticks, sticks_for


def test_cmu_takes_get_the_body_figure(shared_take):
    take = shared_take("HDM_mm_01-02_03_120.c3d")
    sticks = sticks_for(take.canonical, take.positions)
    assert sticks == cmu_sticks(take.canonical) and len(sticks) == len(CMU_STICKS)
    assert {take.canonical[i] for pair in sticks for i in pair} == set(CMU_MARKERS)


def test_other_marker_sets_join_markers_that_keep_their_distance(shared_take):
    take = shared_take("Vicon.c3d", VENDORS)
    sticks = sticks_for(take.canonical, take.positions)
    assert sticks and sticks == rigid_sticks(take.positions)
    for a, b in sticks:
        d = np.linalg.norm(take.positions[:, a] - take.positions[:, b], axis=1)
        d = d[np.isfinite(d)]
        assert d.std() < 0.05 * d.mean(), (take.canonical[a], take.canonical[b])
    joined = {i for pair in sticks for i in pair}
    assert len(joined) > 0.5 * take.n_markers
