"""What made a candidate, in words: every weight the fill used, and older candidates still read."""

from __future__ import annotations

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOptions, GapFill
from mocapfill_gui.engine.fill_meta import Family, MethodRef, PriorParams, Search
from mocapfill_gui.review import provenance
from mocapfill_gui.review.fill_record import read_fill_meta, read_request

PRIOR = MethodRef.of("prior", Family.PRIOR)


def _fill(params=None, ref=PRIOR) -> GapFill:
    return GapFill(Gap(0, 10, 20), np.zeros((10, 3)), ref, params, quality=0.0086)


def test_the_request_keeps_all_four_weights_and_says_where_the_panel_differs():
    asked = FillOptions(method="prior", k=8, w_pose=2.0, w_motion=30.0, w_smooth=500.0, w_skeleton=0.0)
    c = _fill()
    request = provenance.from_options(asked)
    s = provenance.settings_of(c, request)
    assert (s.k, s.w_pose, s.w_motion, s.w_smooth, s.w_skeleton) == (8, 2.0, 30.0, 500.0, 0.0)
    assert provenance.short_text(c, request) == "k 8 · 2/30/500/0"
    assert "pose 2, motion 30, smoothness 500, skeleton 0" in provenance.describe(c, request=request)
    panel = provenance.from_options(FillOptions(method="prior", k=8, w_pose=2.0, w_smooth=500.0))
    assert provenance.differences(s, panel) == ["skeleton 10 (candidate: 0)"]
    assert provenance.from_request(request.record()) == request  # as the autosave keeps it


def test_a_candidate_from_before_the_skeleton_term_shows_the_weights_it_has():
    old = {"method": "prior", "params": {"request": {"method": "prior", "k": 32, "w_pose": 1.0, "w_motion": 30.0,
                                                     "w_smooth": 1000.0}}}  # fmt: skip
    ref, params, _, _ = read_fill_meta(old)
    c, request = _fill(params, ref), read_request(old, ref)
    assert provenance.settings_of(c, request).w_skeleton is None
    assert provenance.short_text(c, request) == "k 32 · 1/30/1000"
    panel = provenance.from_options(FillOptions(method="prior"))
    assert provenance.differences(provenance.settings_of(c, request), panel) == []  # not known, not a difference


def test_a_candidate_without_its_request_is_described_from_its_own_record():
    params = PriorParams(16, 1.0, 30.0, 1000.0, 10.0, False, "cmu_walks", 9000, Search.UNIT, 0.02, True)
    c = _fill(params, PRIOR.chosen_by("auto"))
    s = provenance.settings_of(c)
    assert (s.method, s.k, s.self_prior, s.prior) == ("auto", 16, False, None)
    assert provenance.describe(c) == (
        "auto:prior · k 16 · pose 1, motion 30, smoothness 1000, skeleton 10 · database only · prior cmu_walks "
        "· est. 0.0 mm"
    )
