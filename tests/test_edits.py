"""Edits of recorded samples (swap, cut, relabel): on the arrays, and patched into the file's bytes."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.edits import EditKind, SampleEdit, apply_edits, edited_missing
from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.export_text import export_text
from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.core.take import load_take

SWAP, CUT, RELABEL = EditKind.SWAP, EditKind.CUT, EditKind.RELABEL


def _arrays(n=10, m=4):
    pos = np.arange(n * m * 3, dtype=float).reshape(n, m, 3)
    res = np.arange(n * m, dtype=np.float32).reshape(n, m)
    cam = (np.arange(n * m) % 7).astype(np.uint8).reshape(n, m)
    return pos, res, cam


def test_edits_apply_in_order_each_to_the_result_of_the_ones_before():
    pos, res, cam = _arrays()
    pos[4:6, 3] = np.nan  # marker 3 missing: a gap the relabel fills
    res[4:6, 3] = -1
    edits = [SampleEdit(SWAP, 2, 5, (0, 1)), SampleEdit(CUT, 3, 4, (0,)), SampleEdit(RELABEL, 4, 6, (2, 3))]
    p, r, c = apply_edits(pos, res, cam, edits)
    np.testing.assert_array_equal(p[2, 0], pos[2, 1])  # swapped
    assert np.isnan(p[3, 0]).all() and r[3, 0] == -1 and c[3, 0] == 0  # the swapped sample then cut
    np.testing.assert_array_equal(p[3, 1], pos[3, 0])
    np.testing.assert_array_equal(p[4:6, 3], pos[4:6, 2])  # relabelled, residual and cameras too
    np.testing.assert_array_equal(r[4:6, 3], res[4:6, 2])
    assert np.isnan(p[4:6, 2]).all()  # moved, not copied
    np.testing.assert_array_equal(p[6:], pos[6:])
    assert not np.shares_memory(p, pos)
    miss = edited_missing(np.isnan(pos).any(axis=2), edits)
    np.testing.assert_array_equal(miss, np.isnan(p).any(axis=2))


@pytest.mark.parametrize(
    "edit",
    [
        SampleEdit(SWAP, 3, 3, (0, 1)),
        SampleEdit(SWAP, 0, 11, (0, 1)),
        SampleEdit(SWAP, 0, 2, (0, 0)),
        SampleEdit(CUT, 0, 2, (5,)),
        SampleEdit(RELABEL, 0, 2, (1,)),
    ],
)
def test_an_edit_that_does_not_fit_is_refused(edit):
    pos, res, cam = _arrays()
    with pytest.raises(ValueError):
        apply_edits(pos, res, cam, [edit])


def test_an_edit_keeps_its_record():
    e = SampleEdit(RELABEL, 4, 90, (41, 24))
    assert SampleEdit.from_record(e.to_record()) == e
    with pytest.raises(ValueError):
        SampleEdit.from_record({"kind": "paint", "start": 1, "stop": 2, "markers": [1]})


def test_a_fixed_take_exports_by_patching_samples_and_nothing_else(take_path, tmp_path):
    """Swap, cut and relabel written into the file: moved samples keep their recorded bytes
    (residual, cameras), a cut sample is missing, a fill goes into the cut, every other byte as it was."""
    src = tmp_path / "in.c3d"
    shutil.copy(take_path("01_01.c3d"), src)
    take = load_take(src)
    a, b, m, extra = (take.canonical.index(x) for x in ("LWRA", "LWRB", "RKNE", "RBAC-1"))
    rbac = take.canonical.index("RBAC")
    gap = next(g for g in find_gaps(take.positions).gaps if g.marker == rbac)
    edits = [
        SampleEdit(SWAP, 100, 160, (a, b)),
        SampleEdit(CUT, 500, 503, (m,)),
        SampleEdit(RELABEL, gap.start, gap.start + 5, (extra, rbac)),  # RBAC-1 is missing there: moves nothing
    ]
    fixed = take.edited(edits)
    assert fixed.edits == tuple(edits) and fixed.sha256 == take.sha256 and fixed.positions is not take.positions
    cut = Gap(m, 500, 503)
    assert cut in find_gaps(fixed.positions).gaps
    fill = {cut: np.linspace(take.positions[499, m], take.positions[503, m], 5)[1:4]}
    out = tmp_path / "out.c3d"
    report = export_take(fixed, fill, out)
    assert report.edited == 60 * 2 + 3 + 5 * 2 and report.samples == 3
    back = load_take(out)
    np.testing.assert_array_equal(back.positions[100:160, a], take.positions[100:160, b])
    np.testing.assert_array_equal(back.residuals[100:160, a], take.residuals[100:160, b])
    np.testing.assert_array_equal(back.camera_masks[100:160, b], take.camera_masks[100:160, a])
    np.testing.assert_allclose(back.positions[500:503, m], fill[cut], atol=1e-3)
    assert (back.residuals[500:503, m] == 0).all()
    before, after = src.read_bytes(), out.read_bytes()
    assert len(before) == len(after)
    lay = take.layout
    changed = np.flatnonzero(np.frombuffer(before, np.uint8) != np.frombuffer(after, np.uint8))
    frame, within = np.divmod(changed - lay.data_offset, lay.frame_bytes)
    marker = within // (4 * lay.word)
    touched = {(int(f), int(k)) for f, k in zip(frame, marker)}
    allowed = {(f, k) for f in range(100, 160) for k in (a, b)} | {(f, m) for f in range(500, 503)}
    allowed |= {(f, k) for f in range(gap.start, gap.start + 5) for k in (extra, rbac)}
    assert (changed >= lay.data_offset).all() and touched <= allowed
    trc = export_text(fixed, fill, tmp_path / "out.trc", "trc")
    assert trc.fills == 1


def test_a_fill_over_samples_a_fix_keeps_is_refused(take_path, tmp_path):
    src = tmp_path / "in.c3d"
    shutil.copy(take_path("85_02.c3d"), src)
    take = load_take(src)
    fixed = take.edited([SampleEdit(CUT, 10, 12, (3,))])
    with pytest.raises(ExportError, match="overwrite recorded samples"):
        export_take(fixed, {Gap(3, 10, 13): np.zeros((3, 3))}, tmp_path / "out.c3d")
    assert not (tmp_path / "out.c3d").exists()
    assert fmt.read_layout(src).n_frames == take.n_frames  # the input untouched
