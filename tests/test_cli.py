"""The ``mocapfill`` command as a technician runs it: the entry point in a process of its own, the
commands in this process (``helpers.run_cli``: the same ``main``, without an interpreter start per
call)."""

from __future__ import annotations

import json
import subprocess
import sys

import ezc3d
import numpy as np
import pytest

from helpers import run_cli, write_with_gaps
from mocapfill_gui import __version__

mocapfill = run_cli


@pytest.fixture
def gapped(shared_take, tmp_path):
    take = shared_take("85_02.c3d")
    i = take.canonical.index
    cuts = [(i("LWRA"), 100, 160), (i("LFHD"), 300, 420), (i("RKNE"), 0, 40), (i("RTOE"), 500, 512)]
    return write_with_gaps(take, cuts, tmp_path / "gapped.c3d"), cuts


def test_version_through_the_entry_point():
    p = subprocess.run(
        [sys.executable, "-m", "mocapfill_gui.cli.main", "--version"], capture_output=True, text=True, timeout=300
    )
    assert p.returncode == 0 and p.stdout.strip() == f"mocapfill {__version__}"
    assert mocapfill("--version").stdout == p.stdout


def test_a_usage_error_through_the_entry_point(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "mocapfill_gui.cli.main", "fill", str(tmp_path / "x.c3d"), "-o", str(tmp_path / "o.c3d"),
         "--k", "0"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 2 and "--k must be at least 1" in p.stderr and not p.stdout


def test_gaps_table_and_json(gapped):
    path, cuts = gapped
    p = mocapfill("gaps", path)
    assert p.returncode == 0, p.stderr
    assert "4 gaps in 4 of 41 markers" in p.stdout
    # 85_02 numbers its first frame 1: 0-based frames 300:420 are the file's frames 301..420
    assert "longest gap: LFHD, frames 301..420 (120 frames, 1.00 s)" in p.stdout
    rows = json.loads(mocapfill("gaps", path, "--json").stdout)
    assert {(r["marker_index"], r["start_index"], r["stop_index"]) for r in rows} == set(cuts)
    for r in rows:
        assert {"marker", "subject", "first_frame", "last_frame", "frames", "seconds"} <= r.keys()
        assert r["first_frame"] == r["start_index"] + 1 and r["last_frame"] == r["stop_index"]
        assert r["frames"] == r["stop_index"] - r["start_index"] and r["seconds"] == pytest.approx(r["frames"] / 120)
        assert r["subject"] == "Male"


@pytest.mark.parametrize("method", ["linear", "spline", "pattern", "rigid"])
def test_fill_writes_a_cleaned_file(gapped, tmp_path, method):
    path, cuts = gapped
    before = path.read_bytes()
    out = tmp_path / f"clean_{method}.c3d"
    p = mocapfill("fill", path, "-o", out, "--method", method)
    assert p.returncode == 0, p.stderr
    assert path.read_bytes() == before
    assert "wrote" in p.stdout
    back = ezc3d.c3d(str(out))
    pts = back["data"]["points"]
    filled = [c for c in cuts if not np.isnan(pts[0, c[0], c[1] : c[2]]).any()]
    if method in ("linear", "spline"):
        # the gap at the start of the take has one border only: refused, reported, left missing
        assert (cuts[2][0], 0, 40) not in filled
        assert "not filled" in p.stdout and "start of the take" in p.stdout
    assert len(filled) >= 3
    for m, a, b in filled:
        assert (back["data"]["meta_points"]["residuals"][0, m, a:b] == 0).all()


@pytest.mark.slow
def test_fill_max_gap_and_overwrite_rules(gapped, tmp_path):
    path, _ = gapped
    out = tmp_path / "o.c3d"
    p = mocapfill("fill", path, "-o", out, "--method", "linear", "--max-gap", "0.5")
    assert p.returncode == 0, p.stderr
    assert "longer than --max-gap 0.5 s" in p.stdout
    p = mocapfill("fill", path, "-o", out, "--method", "linear", "--max-gap", "60f", "--overwrite")
    assert p.returncode == 0 and "frames is longer than --max-gap 60f" in p.stdout, p.stderr
    p = mocapfill("fill", path, "-o", out, "--method", "linear", "--max-gap", "0.5s", "--overwrite")
    assert p.returncode == 0 and "longer than --max-gap 0.5 s" in p.stdout
    p = mocapfill("fill", path, "-o", out, "--method", "linear")
    assert p.returncode == 1 and "already exists" in p.stderr and str(out) in p.stderr
    p = mocapfill("fill", path, "-o", path, "--method", "linear")
    assert p.returncode == 1 and "input take" in p.stderr
    assert mocapfill("fill", path, "-o", out, "--method", "linear", "--overwrite").returncode == 0


def test_fill_unknown_marker_is_an_error(gapped, tmp_path):
    path, _ = gapped
    p = mocapfill("fill", path, "-o", tmp_path / "o.c3d", "--method", "linear", "--markers", "NOPE")
    assert p.returncode == 1 and "NOPE" in p.stderr and not (tmp_path / "o.c3d").exists()


@pytest.mark.slow
def test_fill_every_real_file_with_auto_classic(tmp_path):
    """`mocapfill fill` works on every file in ../shared/data (classic methods keep this fast)."""
    from conftest import TAKES, VENDORS

    files = sorted(TAKES.glob("*.c3d")) + sorted(VENDORS.glob("*.c3d"))
    if not files:
        pytest.skip("real data not found")
    for f in files:
        out = tmp_path / f"clean_{f.name}"
        p = mocapfill("fill", f, "-o", out, "--method", "rigid", "-q")
        assert p.returncode == 0, (f.name, p.stderr)
        assert out.exists()
        g = mocapfill("gaps", f)
        assert g.returncode == 0, (f.name, g.stderr)


def test_evaluate_prints_errors_per_method(take_path):
    p = mocapfill(
        "evaluate",
        take_path("85_02.c3d"),
        "--markers",
        "LFHD",
        "--seconds",
        "0.5",
        "--methods",
        "linear",
        "rigid",
        "--cases",
        "2",
    )
    assert p.returncode == 0, p.stderr
    line = next(l for l in p.stdout.splitlines() if l.startswith("LFHD 0.5 s"))
    linear, rigid = (float(v.rstrip("*")) for v in line.split()[-2:])
    assert 0 < rigid < linear  # a head marker on a rigid head cluster
