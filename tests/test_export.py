"""Export round trip on every vendor file: only the accepted fills change, nothing else is lost."""

from __future__ import annotations

import os

import ezc3d
import numpy as np
import pytest

from conftest import VENDOR_FILES, VENDORS, data_file
from helpers import write_with_gaps
from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import AutoTuning, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps

CLASSIC_AUTO = FillOptions(method="auto", auto=AutoTuning(candidates=("rigid", "pattern", "spline", "linear")))


def _params(c) -> dict:
    out = {}
    for g, group in c["parameters"].items():
        for name, p in group.items():
            if name != "__METADATA__":
                v = p["value"]
                out[(g, name)] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


def _gapped_copy(path, tmp_path):
    """The file itself when it has gaps, else a copy with a few cut in."""
    take = load_take(path)
    if take.n_markers == 0 or find_gaps(take.positions).gaps:
        return take
    n = take.n_frames
    a = max(1, n // 3)
    b = min(n, a + max(1, n // 10))
    cuts = [(m, a, b) for m in range(0, take.n_markers, max(1, take.n_markers // 4))]
    return load_take(write_with_gaps(take, cuts, tmp_path / path.name))


@pytest.mark.parametrize("name", VENDOR_FILES)
def test_round_trip(name, tmp_path):
    take = _gapped_copy(data_file(VENDORS, name), tmp_path)
    original = take.path.read_bytes()
    outcomes = fill_gaps(FillContext.from_take(take), find_gaps(take.positions).gaps, CLASSIC_AUTO)
    fills = {o.gap: o.values for o in outcomes if isinstance(o, GapFill)}
    if take.n_markers and take.n_frames >= 10:  # FP_Type3 has 2 frames: nothing to interpolate from
        assert fills, "expected at least one gap to be fillable"
    out = tmp_path / "out" / "clean.c3d"
    out.parent.mkdir()
    report = export_take(take, fills, out)
    assert report.samples == sum(g.frames for g in fills)
    assert take.path.read_bytes() == original  # the input is never modified
    assert os.listdir(out.parent) == ["clean.c3d"]  # no temporary left behind

    # every byte outside the patched samples is unchanged
    written = np.frombuffer(out.read_bytes(), np.uint8)
    changed = np.flatnonzero(written != np.frombuffer(original, np.uint8))
    lay = take.layout
    allowed = set()
    for g in fills:
        for f in range(g.start, g.stop):
            o = lay.data_offset + f * lay.frame_bytes + g.marker * 4 * lay.word
            allowed.update(range(o, o + 4 * lay.word))
    assert set(changed.tolist()) <= allowed

    a, b = ezc3d.c3d(str(take.path)), ezc3d.c3d(str(out))
    assert _params(a) == _params(b)  # every parameter group, events and force plates included
    assert np.array_equal(a["data"]["analogs"], b["data"]["analogs"], equal_nan=True)
    pa, pb = a["data"]["points"], b["data"]["points"]
    untouched = np.ones(pa.shape[1:], bool)
    for g, v in fills.items():
        untouched[g.marker, g.start : g.stop] = False
        tol = 1e-3 if lay.is_float else abs(lay.scale)
        assert np.allclose(pb[:3, g.marker, g.start : g.stop].T, v, atol=tol)
        assert (b["data"]["meta_points"]["residuals"][0, g.marker, g.start : g.stop] == 0).all()
        assert not b["data"]["meta_points"]["camera_masks"][:, g.marker, g.start : g.stop].any()
    assert np.array_equal(pa[:, untouched], pb[:, untouched], equal_nan=True)
    ra, rb = a["data"]["meta_points"]["residuals"][0], b["data"]["meta_points"]["residuals"][0]
    assert np.array_equal(ra[untouched], rb[untouched])


def test_refuses_to_overwrite(shared_take, tmp_path):
    take = shared_take("85_02.c3d")
    with pytest.raises(ExportError, match="input take; refusing to overwrite"):
        export_take(take, {}, take.path)
    existing = tmp_path / "x.c3d"
    existing.write_bytes(b"keep me")
    with pytest.raises(ExportError, match="already exists"):
        export_take(take, {}, existing)
    assert existing.read_bytes() == b"keep me"
    export_take(take, {}, existing, overwrite=True)
    assert existing.read_bytes() == take.path.read_bytes()


def test_refuses_fill_over_recorded_samples(shared_take, tmp_path):
    from mocapfill_gui.core.gaps import Gap

    take = shared_take("85_02.c3d")
    with pytest.raises(ExportError, match="overwrite recorded samples"):
        export_take(take, {Gap(0, 10, 12): np.zeros((2, 3))}, tmp_path / "o.c3d")
    assert not (tmp_path / "o.c3d").exists()


def test_input_changed_since_open_is_refused(take_path, tmp_path):
    src = tmp_path / "t.c3d"
    src.write_bytes(take_path("85_02.c3d").read_bytes())
    take = load_take(src)
    data = bytearray(src.read_bytes())
    data[-1] ^= 0xFF
    src.write_bytes(bytes(data))
    with pytest.raises(ExportError, match="changed on disk"):
        export_take(take, {}, tmp_path / "o.c3d")
    assert not (tmp_path / "o.c3d").exists()
