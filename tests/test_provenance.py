"""What made a candidate, in words: every weight the fill used, and older candidates still read."""

from __future__ import annotations

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOptions, GapFill
from mocapfill_gui.review import provenance


def _fill(params: dict) -> GapFill:
    return GapFill(Gap(0, 10, 20), np.zeros((10, 3)), "prior", params, quality=0.0086)


def test_the_request_keeps_all_four_weights_and_says_where_the_panel_differs():
    asked = FillOptions(method="prior", k=8, w_pose=2.0, w_motion=30.0, w_smooth=500.0, w_skeleton=0.0)
    c = _fill({})
    provenance.stamp([c], provenance.request_settings(asked))
    s = provenance.settings_of(c)
    assert (s.k, s.w_pose, s.w_motion, s.w_smooth, s.w_skeleton) == (8, 2.0, 30.0, 500.0, 0.0)
    assert provenance.short_text(c) == "k 8 · 2/30/500/0"
    assert "pose 2, motion 30, smoothness 500, skeleton 0" in provenance.describe(c)
    panel = provenance.from_options(FillOptions(method="prior", k=8, w_pose=2.0, w_smooth=500.0))
    assert provenance.differences(s, panel) == ["skeleton 10 (candidate: 0)"]


def test_a_candidate_from_before_the_skeleton_term_shows_the_weights_it_has():
    old = {"request": {"method": "prior", "k": 32, "w_pose": 1.0, "w_motion": 30.0, "w_smooth": 1000.0}}
    c = _fill(old)
    assert provenance.settings_of(c).w_skeleton is None
    assert provenance.short_text(c) == "k 32 · 1/30/1000"
    panel = provenance.from_options(FillOptions(method="prior"))
    assert provenance.differences(provenance.settings_of(c), panel) == []  # not known, not a difference
