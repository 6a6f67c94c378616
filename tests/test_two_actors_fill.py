"""The prior fill per actor on a composed two-actor take: each normalised on their own root."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import TAKES, data_file
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.subjects import split_by_subject


def test_split_by_subject(two_actors):
    ctx = FillContext.from_take(load_take(two_actors[0]))
    parts = split_by_subject(ctx)
    assert [p.subject for p in parts] == ["Ben", "Anna"]
    assert all(len(p.ctx.labels) == 41 and "LWRA" in p.ctx.labels for p in parts)
    assert parts[1].ctx.names[0].startswith("Anna:")


@pytest.mark.slow
def test_prior_fills_both_actors_arms(two_actors):
    path, _, truth = two_actors
    take = load_take(path)
    ctx = FillContext.from_take(take)
    gaps = find_gaps(take.positions).gaps
    prior = [str(data_file(TAKES, "85_02.c3d")), str(data_file(TAKES, "85_12.c3d"))]
    outcomes = fill_gaps(ctx, gaps, FillOptions(method="prior", prior=prior))
    assert all(isinstance(o, GapFill) for o in outcomes), [getattr(o, "reason", "") for o in outcomes]
    errors = {}
    for o in outcomes:
        g = o.gap
        err = np.linalg.norm(o.values - truth[g.start : g.stop, g.marker], axis=1)
        errors.setdefault(take.subject_of[g.marker], []).append(float(np.sqrt(np.mean(err**2))))
        assert o.subject == take.subject_of[g.marker] and o.group.startswith(take.subject_of[g.marker])
        poses = o.neighbours.poses
        assert poses.shape[2] == take.n_markers  # neighbour poses in the whole take's columns
        other = [i for i, s in enumerate(take.subject_of) if s != take.subject_of[g.marker]]
        assert np.isnan(poses[:, :, other]).all()
    # a whole forearm hidden for 0.66 s where the arms cross: each hand stays on its own actor
    for subject in ("Ben", "Anna"):
        assert len(errors[subject]) == 5
        assert np.mean(errors[subject]) < 60.0, errors  # measured 30 (Ben) and 23 mm (Anna); spline 100-160
