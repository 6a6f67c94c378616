"""Neighbour search: exact matches found (also through a time-decimated tree), weights, caching."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.engine.prior import neighbours as nb
from mocapfill_gui.engine.prior.database import build_database, make_chunk


@pytest.fixture(scope="module")
def db(request):
    from tests.conftest import TAKES, data_file

    return build_database([data_file(TAKES, "85_02.c3d"), data_file(TAKES, "HDM_mm_01-02_03_120.c3d")])


def _own_features(db, rows, cols, tau):
    return nb.gather_features(db, rows, tuple(cols), tau)


@pytest.mark.parametrize("max_tree_rows", [10**7, 500])
def test_database_poses_find_themselves(db, monkeypatch, max_tree_rows):
    monkeypatch.setattr(nb, "MAX_TREE_ROWS", max_tree_rows)
    cols = tuple(range(0, len(db.labels), 2))
    index = nb.build_index(db, cols, cols, tau=0.05)
    assert (index.stride > 1) == (max_tree_rows == 500)
    rows = np.array([5, 400, 1234, 3000, 4700])
    dist, found = nb.query(db, nb.SplitIndex([index]), _own_features(db, rows, list(cols), 0.05), k=8)
    assert found.shape == dist.shape == (5, 8)
    assert np.array_equal(found[:, 0], rows)  # refined at full frame rate even when decimated
    assert np.allclose(dist[:, 0], 0.0, atol=1e-3)
    assert (np.diff(dist, axis=1) >= -1e-9).all()
    w = nb.kernel_weights(dist)
    assert np.allclose(w.sum(axis=1), 1.0, atol=1e-6)
    assert (np.diff(w, axis=1) <= 1e-7).all()  # nearer neighbours weigh more


def test_indexes_are_cached_by_visible_set_and_survive_a_self_chunk(db, shared_take):

    cache = nb.IndexCache()
    a = cache.get(db, (0, 1, 2, 3, 20, 21), (0, 1, 2, 3, 20, 21, 30))
    b = cache.get(db, (0, 1, 2, 3, 20, 21), (0, 1, 2, 3, 20, 21, 30))
    assert a.parts[0] is b.parts[0] and cache.hits == 1
    cache.get(db, (0, 1, 2, 3), (0, 1, 2, 3, 30))
    assert cache.misses == 2
    take = shared_take("01_01.c3d")
    view = db.with_chunk(make_chunk(take.positions, take.canonical, take.rate, db.labels, db.cluster, sha256="self-x"))
    split = cache.get(view, (0, 1, 2, 3, 20, 21), (0, 1, 2, 3, 20, 21, 30))
    assert split.parts[0] is a.parts[0]  # the big index is reused, only the take's own frames are new
    assert len(split.parts) == 2 and split.parts[1].eligible.min() >= db.n_frames


def test_no_eligible_pose_is_a_clear_error(db):
    chunk = db.chunks[0]
    saved = chunk.present
    try:
        chunk.present = saved.copy()
        chunk.present[:, 5] = False
        other = db.chunks[1]
        saved2 = other.present
        other.present = saved2.copy()
        other.present[:, 5] = False
        with pytest.raises(nb.NoNeighbours, match="no database pose"):
            nb.build_index(db, (0, 1, 2), (0, 1, 2, 5))
    finally:
        chunk.present = saved
        db.chunks[1].present = saved2
