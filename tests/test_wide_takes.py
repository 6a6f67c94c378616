"""On a wide take (more markers than any marker set in use) the per-marker work looks among the
nearest markers only, so it grows linearly with the markers; on the marker sets in use (41-55)
it is the same as among all. Each bound is forced below 85_02's 41 markers here to prove the
narrow path gives what the whole one gives (or keeps the nearest, where it must choose)."""

from __future__ import annotations

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext
from mocapfill_gui.engine.classic import donors
from mocapfill_gui.engine.evaluation import labelled_only
from mocapfill_gui.engine.prior import distances, estimate
from mocapfill_gui.engine.prior.database import build_database


def _ctx(take_path) -> FillContext:
    return labelled_only(FillContext.from_take(load_take(take_path("85_02.c3d"))))


def test_partners_among_the_nearest_are_those_among_all_when_the_nearest_are_all(take_path, monkeypatch):
    local = np.asarray(_ctx(take_path).positions, float)
    cols = [0, 7, 20, 40]
    whole = distances.learn(local, cols).partners
    monkeypatch.setattr(distances, "MAX_CANDIDATES", local.shape[1] - 1)  # every other marker, the narrow way
    near = distances.learn(local, cols).partners
    assert whole and set(whole) == set(near)
    for c in cols:
        assert [p for p, _, _ in whole[c]] == [p for p, _, _ in near[c]]
        assert np.allclose([v[1:] for v in whole[c]], [v[1:] for v in near[c]])


def test_rigidity_per_column_is_the_whole_tables_column(take_path, monkeypatch):
    db = build_database([take_path("85_02.c3d")])
    targets = [3, 0, 17, 3]
    whole = estimate.rigidity(db)[:, targets]
    monkeypatch.setattr(estimate, "WIDE_COLUMNS", 0)
    estimate._RIGIDITY_COLUMNS.clear()
    cols = estimate.rigidity_columns(db, targets)
    assert cols.shape == (len(db.labels), len(targets))
    assert np.array_equal(np.isinf(whole), np.isinf(cols))
    assert np.allclose(whole[np.isfinite(whole)], cols[np.isfinite(cols)], rtol=1e-6, atol=1e-9)


def test_donors_of_a_gap_are_the_nearest_when_there_are_too_many(take_path, monkeypatch):
    view = donors.TakeView.of(_ctx(take_path))
    gap = Gap(marker=5, start=200, stop=230)
    view.positions[gap.start : gap.stop, gap.marker] = np.nan
    view.visible[gap.start : gap.stop, gap.marker] = False
    every = donors.covering_markers(view, gap)
    monkeypatch.setattr(donors, "MAX_DONORS", 6)
    few = donors.covering_markers(view, gap)
    b, _ = donors.borders(view, gap)
    dist = np.linalg.norm(view.positions[b, every] - view.positions[b, gap.marker], axis=1)
    assert len(every) > 6 and list(few) == sorted(every[np.argsort(dist, kind="stable")[:6]])
