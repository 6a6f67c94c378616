"""The take's own partial frames as the prior: takes from other labs with no complete frame."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill, Unfillable
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import cut_scattered, labelled_only, score
from mocapfill_gui.engine.prior import columns
from mocapfill_gui.engine.prior.database import PriorDatabase, make_chunk

OWN = "index on the markers seen through the gap"


def _vendor(vendor_path, name: str) -> FillContext:
    return labelled_only(FillContext.from_take(load_take(vendor_path(name))))


def test_features_keep_enough_poses_that_have_the_targets():
    rng = np.random.default_rng(0)
    n, m = 400, 6
    pos = rng.normal(size=(n, m, 3)) * 100
    pos[:150, 4] = np.nan  # marker 4 seen in most frames, never with ...
    pos[150:, 5] = np.nan  # ... marker 5
    labels = [f"M{i}" for i in range(m)]
    db = PriorDatabase(labels, ("M0", "M1", "M2"))
    db = db.with_chunk(make_chunk(pos, labels, 100.0, labels, ("M0", "M1", "M2")))
    # wanted in this order: 4 first, so 5 (never seen with it) cannot join
    assert columns.choose_features(db, [4, 5, 1, 2], [3]) == [1, 2, 4]
    assert columns.count_rows(db, [4, 5]) == 0
    assert columns.choose_features(db, [1, 2], [4, 5]) == []  # the targets are never seen together


def test_bts_with_no_complete_frame_is_filled_from_its_own_partial_frames(vendor_path):
    ctx = _vendor(vendor_path, "BTS.c3d")  # 52 % of its samples missing
    cut = cut_scattered(ctx, 0.08, 0.3, np.random.default_rng(1))
    assert not np.isfinite(cut.ctx.positions).all(axis=(1, 2)).any()  # not one complete frame
    out = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior"))
    filled = [o for o in out if isinstance(o, GapFill)]
    assert len(filled) >= 0.8 * len(cut.gaps), [o.reason for o in out if isinstance(o, Unfillable)][:3]
    assert OWN in {o.params.search for o in filled}
    # what is left is a marker seen too rarely to be a prior column, and it says so
    assert all("not in the prior database" in o.reason for o in out if isinstance(o, Unfillable))
    assert score(cut, out).rmse < 100.0  # mm


@pytest.mark.slow
def test_vicon_with_a_fifth_of_its_samples_hidden_is_filled_better_than_the_classic_fills(vendor_path):
    ctx = _vendor(vendor_path, "Vicon.c3d")
    cut = cut_scattered(ctx, 0.2, 0.3, np.random.default_rng(3))
    # too few complete frames left for a search that needs every marker
    assert np.isfinite(cut.ctx.positions).all(axis=(1, 2)).sum() < columns.MIN_ROWS
    out = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior"))
    filled = [o for o in out if isinstance(o, GapFill)]
    assert len(filled) >= 0.9 * len(cut.gaps)
    assert sum(o.params.search == OWN for o in filled) >= 0.8 * len(filled)
    prior = score(cut, out)
    spline = score(cut, fill_gaps(cut.ctx, cut.gaps, FillOptions(method="spline")))
    rigid = score(cut, fill_gaps(cut.ctx, cut.gaps, FillOptions(method="rigid")))
    print(f"Vicon 20 % scattered: prior {prior.rmse:.1f} mm, rigid {rigid.rmse:.1f}, spline {spline.rmse:.1f}")
    assert prior.rmse < 0.6 * min(spline.rmse, rigid.rmse)
