"""Body parts searched on their own neighbours: the parts found from the take's own ties, the
part frame's features (seen from the segment a part hangs from), the test that chooses a
search, and a real fill that records what it did."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mocapfill_gui.engine.prior import distances, parts
from mocapfill_gui.engine.prior import neighbours as nb
from mocapfill_gui.engine.prior.database import build_database


@pytest.fixture(scope="module")
def db():
    from tests.conftest import TAKES, data_file

    return build_database([data_file(TAKES, "85_02.c3d"), data_file(TAKES, "HDM_mm_01-02_03_120.c3d")])


@pytest.fixture(scope="module")
def take_01():
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext
    from mocapfill_gui.engine.evaluation import labelled_only
    from tests.conftest import TAKES, data_file

    return labelled_only(FillContext.from_take(load_take(data_file(TAKES, "01_01.c3d"))))


def _prepared(ctx, db, labels, start, stop):
    from mocapfill_gui.engine.api import FillOptions
    from mocapfill_gui.engine.evaluation import cut_at
    from mocapfill_gui.engine.prior.fill import prepare

    cut = cut_at(ctx, [ctx.labels.index(m) for m in labels], start, stop)
    return cut, prepare(cut.ctx, db, cut.gaps, FillOptions(method="prior"))


@pytest.mark.parametrize(
    "part, expected",
    [
        ("both arms", [("LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN"), ("RSHO", "RUPA", "RELB", "RFRM")]),
        ("left leg", [("LTHI", "LKNE", "LSHN", "LANK", "LHEE", "LTOE", "LMT5")]),
        ("head", [("LFHD", "RFHD", "LBHD", "RBHD")]),
    ],
)
def test_parts_are_the_limbs_the_take_ties_together(db, take_01, part, expected):
    """Without knowing the marker set: both arms hidden are two parts (left, right), a leg or the
    head one, from which markers are each other's least-varying partners in the take."""
    from mocapfill_gui.engine.evaluation import BODY_PARTS

    _, p = _prepared(take_01, db, BODY_PARTS[part], 1200, 1440)
    targets = [db.labels.index(m) for m in BODY_PARTS[part]]
    found = parts.split(distances.learn(p.local, targets), targets)
    names = [{db.labels[c] for c in group} for group in found]
    assert len(found) == len(expected)
    for want in expected:
        assert sum(set(want) <= got for got in names) == 1


def test_a_part_frame_does_not_see_the_body_turn_around_it(db):
    """Features seen from a part's anchors are the same whatever rigid motion the whole pose
    makes (the spine's bend is what the pelvis frame sees and this frame does not)."""
    rows = np.arange(100, 4000, 97)
    cols = [db.labels.index(m) for m in ("LELB", "LWRA", "LFIN", "C7", "CLAV", "STRN", "T10")]
    frame = nb.frame_of(db, tuple(cols[3:]))
    pose = db.gather(rows, cols, "pose").astype(np.float64)
    vel = db.gather(rows, cols, "vel").astype(np.float64)
    rot = Rotation.from_euler("xyz", [0.7, -1.9, 2.4]).as_matrix()
    moved, moved_vel = pose @ rot.T + np.array([300.0, -80.0, 1200.0]), vel @ rot.T
    a = nb.take_features(pose, vel, 0.05, 0.0, frame, pose[:, 3:])
    b = nb.take_features(moved, moved_vel, 0.05, 0.0, frame, moved[:, 3:])
    assert np.abs(a - b).max() < 1e-2  # mm, float32
    plain = nb.take_features(pose, vel, 0.05)
    assert np.abs(plain - nb.take_features(moved, moved_vel, 0.05)).max() > 100  # the pelvis frame does


@pytest.mark.parametrize("max_tree_rows", [10**7, 500])
def test_a_part_frame_index_finds_database_poses_themselves(db, monkeypatch, max_tree_rows):
    """The frames fitted once per tree row at the build and those fitted for rows found between
    them (a decimated tree) give the features the take's own poses give: a pose finds itself."""
    monkeypatch.setattr(nb, "MAX_TREE_ROWS", max_tree_rows)
    anchors = tuple(db.labels.index(m) for m in ("C7", "CLAV", "STRN", "T10"))
    cols = tuple(sorted(set(anchors) | {db.labels.index(m) for m in ("RSHO", "RELB", "LKNE")}))
    frame = nb.frame_of(db, anchors)
    index = nb.build_index(db, cols, cols, tau=0.05, frame=frame)
    assert index.placing is not None and (index.stride > 1) == (max_tree_rows == 500)
    rows = np.array([7, 401, 1235, 3001, 4701])
    pose = db.gather(rows, list(range(len(db.labels))), "pose").astype(np.float64)
    vel = db.gather(rows, list(range(len(db.labels))), "vel").astype(np.float64)
    feats = nb.take_features(pose[:, list(cols)], vel[:, list(cols)], 0.05, 0.0, frame, pose[:, list(anchors)])
    assert np.allclose(index.features(db, rows), feats, atol=1e-2)
    dist, found = nb.query(db, nb.SplitIndex([index]), feats, k=4)
    assert np.array_equal(found[:, 0], rows) and np.allclose(dist[:, 0], 0.0, atol=1e-2)


def test_the_test_scores_the_whole_pose_search_beside_the_others(db, take_01):
    """The chosen search is the best-tested one; the whole-pose search's own error is kept for
    the blend, whose weight falls as the chosen search's error approaches it."""
    from mocapfill_gui.engine.evaluation import BODY_PARTS
    from mocapfill_gui.engine.prior.estimate import anchor_markers

    _, p = _prepared(take_01, db, BODY_PARTS["left arm"], 1200, 1440)
    part = [db.labels.index(m) for m in BODY_PARTS["left arm"]]
    seen = np.isfinite(p.local[1200:1440]).all(axis=(0, 2))
    order = anchor_markers(db, [int(j) for j in np.flatnonzero(seen) if j not in part], part, int(seen.sum()))
    how = parts.choose_search(p, part, order, 240, 32, 0.05, 4)
    assert np.isfinite(how.error) and np.isfinite(how.whole_error) and how.error <= how.whole_error
    assert how.whole or how.features != tuple(order) or how.frame  # the whole-pose search winning is whole
    if not how.whole:
        assert 0.5 <= how.weight < 1.0
        assert set(how.features) <= set(order) and (not how.frame or set(how.frame) <= set(how.features))
    assert parts.PartSearch((1,), (), 10.0, 10.0).weight == pytest.approx(0.5)
    assert parts.PartSearch((1,), (), 10.0, 20.0).weight == pytest.approx(0.8)
    assert parts.PartSearch((1,), whole=True).weight == 0.0


def test_a_search_that_wins_by_less_than_chance_is_not_used(db, take_01, monkeypatch):
    """The winner of the test is used only where its gain over the whole pose is larger than the
    test frames' scatter: asked for an impossible margin, every part is the whole pose's."""
    from mocapfill_gui.engine.evaluation import BODY_PARTS
    from mocapfill_gui.engine.prior.estimate import anchor_markers

    _, p = _prepared(take_01, db, BODY_PARTS["left arm"], 1200, 1440)
    part = [db.labels.index(m) for m in BODY_PARTS["left arm"]]
    seen = np.isfinite(p.local[1200:1440]).all(axis=(0, 2))
    order = anchor_markers(db, [int(j) for j in np.flatnonzero(seen) if j not in part], part, int(seen.sum()))
    sure = parts.choose_search(p, part, order, 240, 32, 0.05, 4)
    monkeypatch.setattr(parts, "CONFIDENCE", 1e9)
    unsure = parts.choose_search(p, part, order, 240, 32, 0.05, 4)
    assert not sure.whole and unsure.whole and unsure.weight == 0.0
    assert (unsure.error, unsure.whole_error) == (sure.error, sure.whole_error)


def test_a_fill_records_each_parts_search_and_off_is_the_whole_pose(take_path, take_01):
    """A real fill of a hidden left leg and left arm: the part that uses its own search (the leg,
    which wins its test by more than chance there) says so in its record (features, frame,
    weight, test errors) and names the neighbours of the heavier search, the other none; with
    ``parts`` off the fill is the whole-pose search's alone, as before."""
    from mocapfill_gui.engine.api import FillOptions, GapFill
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at
    from mocapfill_gui.engine.fill_meta import PriorParams

    leg, arm = BODY_PARTS["left leg"], BODY_PARTS["left arm"]
    cut = cut_at(take_01, [take_01.labels.index(m) for m in leg + arm], 1500, 1740)
    prior = [str(take_path(n)) for n in ("85_02.c3d", "HDM_mm_01-02_03_120.c3d")]
    on = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", prior=prior))
    tuning = replace(FillOptions().prior_tuning, parts=False)
    off = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", prior=prior, prior_tuning=tuning))
    assert all(isinstance(o, GapFill) for o in on + off)
    searched = [o for o in on if isinstance(o.params, PriorParams) and o.params.part is not None]
    assert {take_01.labels[o.gap.marker] for o in searched} == set(leg)
    for o in searched:
        rec = o.params.part
        assert 0.0 < rec.weight < 1.0 and rec.test_error <= rec.whole_test_error
        assert set(rec.seen_from) <= set(rec.features)
        assert o.neighbours is not None and o.neighbours.poses is not None
    assert not any(o.params.part is not None for o in off)
    differ = {take_01.labels[a.gap.marker] for a, b in zip(on, off) if not np.allclose(a.values, b.values)}
    assert set(leg) <= differ


def test_the_test_searches_the_database_the_fill_searches(db, take_01):
    """The test's rows come from every source of the fill's database, prior files and the take's
    own frames alike; each own row knows its take frame (to keep a test frame's near ones out),
    a prior file's row none."""
    from mocapfill_gui.engine.api import FillOptions
    from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at
    from mocapfill_gui.engine.prior.fill import prepare
    from mocapfill_gui.engine.prior.resolve import resolve_prior

    cut = cut_at(take_01, [take_01.labels.index(m) for m in BODY_PARTS["left arm"]], 1200, 1440)
    view = resolve_prior(db, cut.ctx, FillOptions(method="prior"))
    assert len(view.chunks) == len(db.chunks) + 1
    cols = [db.labels.index(m) for m in ("C7", "STRN", "LSHO", "LELB", "LWRA")]
    rows, own_frame = parts._pool(view, cols)
    ci, fr = view.locate(rows)
    assert set(ci) == set(range(len(view.chunks)))  # every source in the sample
    own = ci == len(db.chunks)
    assert np.array_equal(own_frame[own], fr[own]) and (own_frame[~own] == -1).all()
    assert not ((own_frame >= 1200) & (own_frame < 1440)).any()  # the hidden frames are not rows
    local = prepare(cut.ctx, view, cut.gaps, FillOptions(method="prior")).local
    assert np.allclose(view.gather(rows[own], cols), local[own_frame[own]][:, cols], atol=0.05)  # mm
