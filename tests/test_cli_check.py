"""``mocapfill check`` and ``--fix`` of ``fill`` and ``batch`` as a technician runs them (in this process,
``helpers.run_cli``; the batch through its own processes), on a real take with one fault of each kind
(a swap, a spike, an unlabelled fragment in a gap)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from helpers import run_cli, write_with_faults
from mocapfill_gui.core.take import load_take

CLI = [sys.executable, "-m", "mocapfill_gui.cli.main"]
mocapfill = run_cli


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    from conftest import TAKES, data_file

    folder = tmp_path_factory.mktemp("faulty")
    return write_with_faults(load_take(data_file(TAKES, "85_02.c3d")), folder / "faulty.c3d")


def test_check_lists_each_fault_with_its_frames_fix_and_basis(faulty):
    path, faults, _ = faulty
    p = mocapfill("check", path)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[-1] == "3 findings: 1 swap, 1 spike, 1 fragment"
    swap = next(line for line in lines if line.startswith("swap"))
    assert "LWRA LWRB" in swap and "201..260" in swap and "swap back" in swap and "mends their ties" in swap
    assert any(line.startswith("spike") and "RKNE" in line and "501..503" in line and " cut " in line for line in lines)
    assert any(line.startswith("fragment") and "*7 RFHD" in line and "label the fragment" in line for line in lines)
    rows = json.loads(mocapfill("check", path, "--json").stdout)
    got = {r["kind"]: (tuple(r["marker_indices"]), r["start_index"], r["stop_index"]) for r in rows}
    assert got == faults
    for r in rows:
        assert r["first_frame"] == r["start_index"] + 1 and r["last_frame"] == r["stop_index"]
        assert 0.5 < r["confidence"] <= 1 and r["basis"] and r["subject"] == "Male"
    only = json.loads(mocapfill("check", path, "--json", "--kinds", "spikes").stdout)
    assert [r["kind"] for r in only] == ["spike"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["check", "{path}", "--kinds", "swap"], "--kinds takes swaps, spikes and fragments"),
        (["fill", "{path}", "-o", "{out}", "--fix", "holes"], "--fix takes swaps, spikes and fragments"),
        (["fill", "{path}", "-o", "{out}", "--fix", "swaps", "--fix-confidence", "2"], "between 0 and 1"),
        (["fill", "{path}", "-o", "{out}", "--fix-confidence", "0.9"], "--fix-confidence needs --fix"),
    ],
)
def test_bad_kinds_and_confidences_are_usage_errors(faulty, tmp_path, args, message):
    path = faulty[0]
    p = mocapfill(*[a.format(path=path, out=tmp_path / "out.c3d") for a in args])
    assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out.c3d").exists()


def test_fill_with_fix_writes_the_clean_take_and_reports_every_fix(faulty, tmp_path):
    path, faults, truth = faulty
    out, report = tmp_path / "out.c3d", tmp_path / "report.json"
    p = mocapfill("fill", path, "-o", out, "--method", "rigid", "--fix", "swaps,spikes,fragments", "--report", report)
    assert p.returncode == 0, p.stderr
    assert "fixed        swap LWRA LWRB 201..260: swap back" in p.stdout
    assert "fixed 3 findings, then filled 1 of 1 gaps" in p.stdout
    doc = json.loads(report.read_text())
    assert doc["summary"]["fixes"] == 3 and [f["kind"] for f in doc["fixes"]] == ["swap", "spike", "fragment"]
    assert [(g["marker"], g["start_index"], g["stop_index"]) for g in doc["gaps"]] == [("RKNE", 500, 503)]
    back = load_take(out).positions
    spike = faults["spike"][0][0]
    keep = [m for m in range(truth.shape[1]) if m != spike]
    np.testing.assert_array_equal(back[:, keep], truth[:, keep])  # swap and fragment: the recorded samples
    assert np.abs(back[500:503, spike] - truth[500:503, spike]).max() < 10  # the cut spike, filled
    np.testing.assert_array_equal(back[:500, spike], truth[:500, spike])


def test_fill_without_fix_leaves_the_faults_and_reports_no_fixes(faulty, tmp_path):
    path, _, _ = faulty
    p = mocapfill("fill", path, "-o", tmp_path / "out.c3d", "--method", "linear", "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["fixes"] is None and doc["summary"]["fixes"] == 0
    assert [(g["marker"], g["start_index"]) for g in doc["gaps"] if g["marker"] != "*7"] == [("RFHD", 600)]


def test_fix_confidence_leaves_findings_below_it(faulty, tmp_path):
    path, _, _ = faulty
    p = mocapfill("fill", path, "-o", tmp_path / "o.c3d", "--fix", "spikes", "--fix-confidence", "0.999", "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["fixes"] == [] and "below --fix-confidence 0.999" not in p.stdout  # --json: no table
    q = mocapfill("fill", path, "-o", tmp_path / "o2.c3d", "--fix", "spikes", "--fix-confidence", "0.999")
    assert "not fixed    1 finding(s) below --fix-confidence 0.999" in q.stdout


@pytest.mark.slow
def test_batch_with_fix_equals_fill_with_fix(faulty, tmp_path):
    path, _, _ = faulty
    out = tmp_path / "out"
    p = subprocess.run([*CLI, "batch", path, "-o", out, "--method", "rigid", "--fix", "swaps,spikes,fragments",
                        "--workers", "1"], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "mocapfill-batch-report.json").read_text())
    assert doc["summary"]["fixes"] == 3 and doc["settings"]["fix"] == ["swap", "spike", "fragment"]
    assert [f["kind"] for f in doc["fixes"]] == ["swap", "spike", "fragment"]
    assert (out / "mocapfill-batch-report.csv").read_text().count("\nfix,") == 3
    alone = tmp_path / "alone.c3d"
    q = mocapfill("fill", path, "-o", alone, "--method", "rigid", "--fix", "swaps,spikes,fragments")
    assert q.returncode == 0, q.stderr
    assert (out / path.name).read_bytes() == alone.read_bytes()
    again = subprocess.run([*CLI, "batch", path, "-o", out, "--method", "rigid", "--workers", "1"],
                           capture_output=True, text=True, timeout=600)  # fmt: skip
    assert (
        again.returncode == 0
        and json.loads((out / "mocapfill-batch-report.json").read_text())["summary"]["filled"] == 1
    )  # other settings (no --fix): the take is filled again, not taken as up to date
