"""Takes over 65,535 frames: every frame the data holds is read, and a clamped header is said."""

from __future__ import annotations

import ezc3d
import numpy as np
import pytest

from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take

FRAMES = 70_000


def _write(path, extra=None, frames=FRAMES):
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = ["A", "B", "C"]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    rng = np.random.default_rng(1)
    pts = np.ones((4, 3, frames))
    pts[:3] = 500 + rng.normal(0, 50, (3, 3, frames))
    pts[:3, 1, 68_000:68_100] = np.nan  # a gap past frame 65,535
    pts[:3, 2, 100:110] = np.nan
    c["data"]["points"] = pts
    for (group, name), value in (extra or {}).items():
        c.add_parameter(group, name, value)
    c.write(str(path))
    return path


@pytest.mark.slow
def test_ezc3d_clamped_header_reads_every_frame(tmp_path):
    path = _write(tmp_path / "long.c3d")
    assert ezc3d.c3d(str(path))["data"]["points"].shape[2] == 65_535  # ezc3d itself drops the rest
    take = load_take(path)
    assert take.n_frames == FRAMES
    assert any("65535" in w and f"{FRAMES} complete frames" in w for w in take.layout.warnings)
    gaps = {(g.marker, g.start, g.stop) for g in find_gaps(take.positions).gaps}
    assert (1, 68_000, 68_100) in gaps and (2, 100, 110) in gaps
    assert np.isfinite(take.positions[-1]).all()


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra",
    [
        {("POINT", "LONG_FRAMES"): [float(FRAMES)]},
        {("TRIAL", "ACTUAL_START_FIELD"): [1, 0], ("TRIAL", "ACTUAL_END_FIELD"): [FRAMES & 0xFFFF, FRAMES >> 16]},
    ],
    ids=["POINT:LONG_FRAMES", "TRIAL fields"],
)
def test_long_frame_parameters_decide(tmp_path, extra):
    take = load_take(_write(tmp_path / "long.c3d", extra))
    assert take.n_frames == FRAMES and not take.layout.warnings


def test_disagreeing_long_frames_is_said(tmp_path):
    """POINT:LONG_FRAMES disagrees with the header: the count matching the file's size wins, with a warning."""
    take = load_take(_write(tmp_path / "short.c3d", {("POINT", "LONG_FRAMES"): [900.0]}, frames=1000))
    assert take.n_frames == 1000
    assert any("POINT:LONG_FRAMES says 900" in w for w in take.layout.warnings)
