"""The bounded reader agrees with ezc3d (positions) and the `c3d` package (residual word) on every real file."""

from __future__ import annotations

import warnings

import ezc3d
import numpy as np
import pytest

from conftest import TAKE_FILES, TAKES, VENDOR_FILES, VENDORS, data_file
from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.take import canonical_label, load_take

ALL = [(TAKES, n) for n in TAKE_FILES] + [(VENDORS, n) for n in VENDOR_FILES]


@pytest.mark.parametrize("folder,name", ALL, ids=[n for _, n in ALL])
def test_matches_ezc3d(folder, name):
    path = data_file(folder, name)
    take = load_take(path)
    ref = ezc3d.c3d(str(path))
    pts = ref["data"]["points"][:3].transpose(2, 1, 0)
    assert take.positions.shape == pts.shape
    assert np.array_equal(np.isnan(take.positions), np.isnan(pts))
    if pts.size:
        assert np.nanmax(np.abs(take.positions - pts), initial=0) < 1e-4
        # ezc3d 1.7.2 swaps the bytes of the fourth word against the C3D standard: its residual is
        # the camera-mask byte and its camera mask the residual byte (the `c3d` test below is the oracle)
        scale = abs(take.layout.scale)
        seen = ~np.isnan(take.positions).any(axis=2)
        ez_res = ref["data"]["meta_points"]["residuals"][0].T
        ez_cams = np.packbits(ref["data"]["meta_points"]["camera_masks"].transpose(2, 1, 0), axis=-1, bitorder="little")
        assert np.array_equal(np.rint(ez_res[seen] / scale).astype(int) & 0x7F, take.camera_masks[seen])
        assert np.array_equal(ez_cams[..., 0][seen], np.rint(take.residuals[seen] / scale).astype(int) & 0x7F)
    labels = ref["parameters"]["POINT"]["LABELS"]["value"][: take.n_markers] if take.n_markers else []
    assert take.labels == list(labels)
    assert take.canonical == [canonical_label(s) for s in labels]
    assert take.rate == pytest.approx(ref["header"]["points"]["frame_rate"] or take.rate)


def test_take_metadata(take_path, vendor_path):
    t = load_take(take_path("01_01.c3d"))
    assert (t.n_markers, t.n_frames, t.rate, t.units, t.first_frame) == (
        42,
        2751,
        120.0,
        "mm",
        40,
    )  # header numbering is 1-based
    assert "LFHD" in t.canonical and all(":" not in c for c in t.canonical)
    assert load_take(vendor_path("FP_Type1.c3d")).units == "m"
    kistler = load_take(vendor_path("Kistler.c3d"))
    assert kistler.n_markers == 0 and kistler.n_frames > 0 and kistler.positions.shape == (kistler.n_frames, 0, 3)


def test_stale_frame_count_is_read_with_a_warning(vendor_path):
    """The Optotrak export states 1149 frames but holds exactly 29; read them and say so."""
    t = load_take(vendor_path("Optotrak.c3d"))
    assert t.n_frames == 29
    assert any("29 complete frames" in w for w in t.layout.warnings)


@pytest.mark.parametrize("proc", [fmt.INTEL, fmt.DEC, fmt.MIPS])
def test_float_codecs_round_trip(proc):
    v = np.array([1.0, -2.5, 1234.5678, 0.0, -1e-3, 3e5], dtype=np.float32)
    back = fmt.decode_float(np.frombuffer(fmt.encode_float(v, proc), dtype=np.uint8), proc)
    assert np.array_equal(back, v)


def test_dec_float_known_bytes():
    # VAX F-float 1.0 is the longword 0x00004080, stored little-endian as 80 40 00 00
    assert fmt.decode_float(bytes([0x80, 0x40, 0, 0]), fmt.DEC)[0] == 1.0


@pytest.mark.parametrize("folder,name", ALL, ids=[n for _, n in ALL])
def test_residual_word_as_the_standard_says(folder, name):
    """Low byte residual (x |POINT:SCALE|), high byte camera mask, as the `c3d` package reads it."""
    c3d = pytest.importorskip("c3d", reason="the c3d package (a second reader) is not installed")
    path = data_file(folder, name)
    take = load_take(path)
    if not take.n_markers:
        return
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            frames = np.stack([pts for _, pts, _ in c3d.Reader(f).read_frames(check_nan=False)])
        except (AssertionError, ValueError, KeyError) as e:  # e.g. its strict analog-rate check
            pytest.skip(f"the c3d package cannot read {name}: {e}")
    assert frames.shape[0] == take.n_frames
    seen = ~np.isnan(take.positions).any(axis=2)
    np.testing.assert_allclose(take.residuals[seen], frames[..., 3][seen], atol=1e-3)
    assert np.array_equal(take.camera_masks[seen], frames[..., 4][seen].astype(np.uint8))
    assert (take.residuals[~seen] == -1).all()
