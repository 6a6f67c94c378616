"""Root normalisation on real takes: exact round trips, acrobatics, hidden cluster markers."""

from __future__ import annotations

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.prior.normalise import (
    CMU_PELVIS,
    denormalise,
    find_root_cluster,
    normalise,
    take_root,
)


@pytest.fixture(scope="module")
def acro(request):
    from tests.conftest import TAKES, data_file

    return load_take(data_file(TAKES, "85_02.c3d"))


def test_round_trip_is_identity_including_upside_down_frames(acro):
    cluster, root = take_root(acro.positions, acro.canonical)
    assert cluster == CMU_PELVIS
    back = denormalise(normalise(acro.positions, root), root)
    assert np.nanmax(np.abs(back - acro.positions)) < 1e-6
    rot = root.rotation
    assert np.allclose(np.einsum("fji,fjk->fik", rot, rot), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(rot), 1.0)


def test_head_stays_above_pelvis_in_root_frame_when_body_is_upside_down(acro):
    labels = acro.canonical
    _, root = take_root(acro.positions, labels)
    local = normalise(acro.positions, root)
    head_world_z = acro.positions[:, labels.index("LFHD"), 2] - acro.positions[:, labels.index("LFWT"), 2]
    upside = head_world_z < 0
    assert upside.mean() > 0.05  # the take really has inverted frames
    head_local = local[:, labels.index("LFHD")]
    # The head's direction from the pelvis is body-fixed: same local axis whatever the world says.
    axis = np.argmax(np.abs(np.nanmean(head_local, axis=0)))
    sign = np.sign(np.nanmean(head_local[:, axis]))
    assert (np.sign(head_local[upside, axis]) == sign).mean() > 0.99
    assert (np.sign(head_local[~upside, axis]) == sign).mean() > 0.99


def test_one_hidden_cluster_marker_barely_moves_the_root(acro):
    labels = acro.canonical
    _, root = take_root(acro.positions, labels)
    hidden = acro.positions.copy()
    hidden[100:300, labels.index("RBWT")] = np.nan
    _, root2 = take_root(hidden, labels)
    assert root2.measured[100:300].all()
    assert np.abs(root2.origin[100:300] - root.origin[100:300]).max() < 25.0  # mm; 3 of 4 markers still fit
    cosang = (np.einsum("fij,fij->f", root2.rotation[100:300], root.rotation[100:300]) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))).max() < 8.0


def test_hidden_cluster_is_interpolated_in_time(acro):
    labels = acro.canonical
    _, root = take_root(acro.positions, labels)
    hidden = acro.positions.copy()
    for lab in ("LFWT", "RFWT", "LBWT"):
        hidden[400:412, labels.index(lab)] = np.nan
    _, root2 = take_root(hidden, labels)
    assert not root2.measured[400:412].any() and root2.measured[:400].all()
    assert np.isfinite(root2.rotation).all() and np.isfinite(root2.origin).all()
    assert np.abs(root2.origin[400:412] - root.origin[400:412]).max() < 60.0
    # a gap at the very start holds the first measured root
    hidden[:5, [labels.index(c) for c in CMU_PELVIS]] = np.nan
    _, root3 = take_root(hidden, labels)
    assert np.allclose(root3.origin[:5], root3.origin[5])


def test_rigid_cluster_found_without_known_labels(acro):
    labels = [f"M{i}" for i in range(len(acro.canonical))]
    cluster = find_root_cluster(acro.positions, labels)
    idx = [labels.index(c) for c in cluster]
    assert len(idx) >= 3
    d = np.linalg.norm(acro.positions[:, idx[0]] - acro.positions[:, idx[1]], axis=1)
    assert d.std() / d.mean() < 0.05  # the chosen markers really keep their distances
    _, root = take_root(acro.positions, labels, cluster)
    back = denormalise(normalise(acro.positions, root), root)
    assert np.nanmax(np.abs(back - acro.positions)) < 1e-6
