"""``mocapfill-gui --self-test``: the installation check that the bundle's smoke test runs, here
from the source tree; and the unattended mode in which a dialog ends the program instead of
waiting for a click that never comes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import write_with_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.registry import METHODS

pytestmark = pytest.mark.gui
REPO = Path(__file__).resolve().parents[1]
CUTS = [("LFHD", 100, 130), ("RKNE", 300, 340), ("LWRA", 500, 560)]


def _env(tmp_path: Path, **extra) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(REPO), **extra)
    for var in ("MOCAPFILL_CONFIG_DIR", "MOCAPFILL_DATA_DIR", "MOCAPFILL_CACHE_DIR"):
        env[var] = str(tmp_path / var.split("_")[1].lower())
    return env


def cut_small_take(take_path, folder: Path) -> Path:
    real = load_take(take_path("85_02.c3d"))
    folder.mkdir(parents=True, exist_ok=True)
    cuts = [(real.canonical.index(lab), a, b) for lab, a, b in CUTS]
    return write_with_gaps(real, cuts, folder / "85_02 with gaps.c3d")


@pytest.mark.slow
def test_self_test_opens_fills_with_every_method_and_exports(take_path, tmp_path):
    take = cut_small_take(take_path, tmp_path / "takes")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "mocapfill_gui", "--self-test", str(out), str(take)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=_env(tmp_path), timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr[-3000:]
    report = json.loads(p.stdout.strip().splitlines()[-1])
    assert report == json.loads((out / "self-test.json").read_text())
    assert report["ok"] and report["take"] == str(take) and report["gaps"] == len(CUTS)
    assert report["demo_gaps"] == 15
    assert set(report["methods"]) == set(METHODS)
    assert all(m["filled"] == len(CUTS) for m in report["methods"].values()), report["methods"]
    assert report["export"]["missing_after"] < report["export"]["missing_before"]
    cleaned = load_take(report["export"]["path"])
    assert cleaned.n_frames == 810 and not (cleaned.residuals[100:130] < 0).all()


@pytest.mark.slow
def test_a_dialog_in_unattended_mode_ends_the_program(tmp_path):
    missing = tmp_path / "nope.c3d"
    env = _env(tmp_path, MOCAPFILL_FAIL_ON_DIALOG="1", MOCAPFILL_SMOKE_EXIT_MS="60000")
    p = subprocess.run(
        [sys.executable, "-m", "mocapfill_gui", str(missing)], capture_output=True, text=True, env=env, timeout=120
    )
    assert p.returncode == 3, p.stdout + p.stderr
    assert "Cannot open take" in p.stderr and str(missing) in p.stderr


@pytest.mark.slow
def test_self_test_of_a_take_without_gaps_fails_and_says_why(take_path, tmp_path):
    cmd = [sys.executable, "-m", "mocapfill_gui", "--self-test", str(tmp_path / "out"), str(take_path("85_02.c3d"))]
    p = subprocess.run(cmd, capture_output=True, text=True, env=_env(tmp_path), timeout=300)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "has no gaps" in json.loads(p.stdout.strip().splitlines()[-1])["failed"]
