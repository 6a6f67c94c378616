"""Every option is checked before any work starts (a bad one is exit 2 with the reason), and text
from a file cannot drive the user's terminal."""

from __future__ import annotations

import pytest

from helpers import run_cli, write_with_gaps


@pytest.mark.parametrize(
    "args, words",
    [
        (["--k", "0"], "--k must be at least 1"),
        (["--k", "-1"], "--k must be at least 1"),
        (["--max-gap", "nan"], "--max-gap must be a positive number"),
        (["--max-gap", "-1"], "--max-gap must be a positive number"),
        (["--max-gap", "0f"], "--max-gap must be a positive whole number of frames"),
        (["--max-gap", "1.5f"], "--max-gap must be a positive whole number of frames"),
        (["--max-gap", "2 min"], "--max-gap needs a length such as 1.5 (seconds), 1.5s or 120f"),
        (["--w-pose", "-1"], "--w-pose must be zero or a positive number"),
        (["--w-smooth", "nan"], "--w-smooth must be zero or a positive number"),
        (["--w-skeleton", "-1"], "--w-skeleton must be zero or a positive number"),
        (["--prior", "{empty}"], "neither a prior database nor holds any .c3d take"),
        (["--prior", "{missing}"], "no such database, file or folder"),
        (["--w-motion", "inf"], "--w-motion must be zero or a positive number"),
        (["--method", "linear", "--donors", "LFHD"], "--method linear takes no donors"),
        (["--donors", "LFHD"], "--method auto takes no donors"),
        (["--method", "pattern", "--donors", "LFHD", "RFHD"], "follows exactly 1 donor, not 2"),
        (["--method", "rigid", "--donors", "LFHD", "RFHD"], "needs at least 3 donors, not 2"),
    ],
)
def test_fill_refuses_bad_options_before_reading_the_take(take_path, tmp_path, args, words):
    (tmp_path / "empty").mkdir()
    args = [a.format(empty=tmp_path / "empty", missing=tmp_path / "nope") for a in args]
    out = tmp_path / "out.c3d"
    p = run_cli("fill", take_path("85_02.c3d"), "-o", out, *args)
    assert p.returncode == 2 and words in p.stderr, p.stderr
    assert not out.exists()


def test_unknown_donors_are_an_error_not_ignored(shared_take, tmp_path):
    t = shared_take("85_02.c3d")
    cut = write_with_gaps(t, [(t.canonical.index("LWRA"), 100, 130)], tmp_path / "cut.c3d")
    p = run_cli("fill", cut, "-o", tmp_path / "out.c3d", "--method", "pattern", "--donors", "NOPE")
    assert p.returncode in (1, 2) and "NOPE" in p.stderr and not (tmp_path / "out.c3d").exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--scattered", "2"], "--scattered must be at most 0.3"),
        (["--scattered", "nan"], "--scattered must be a positive number"),
        (["--seconds", "nan"], "--seconds must be a positive number"),
        (["--seconds", "1", "30"], "too short to cut a 30 s gap"),
        (["--cases", "0"], "--cases must be a positive whole number"),
    ],
)
def test_evaluate_refuses_bad_options_at_once(take_path, args, words):
    p = run_cli("evaluate", take_path("85_02.c3d"), *args)
    assert p.returncode == 2 and words in p.stderr, p.stderr


def test_terminal_control_codes_in_labels_are_shown_not_obeyed(shared_take, tmp_path):
    t = shared_take("85_02.c3d")
    cut = write_with_gaps(t, [(t.canonical.index("LFHD"), 100, 130)], tmp_path / "cut.c3d")
    data = cut.read_bytes()
    at = data.index(b"LFHD", 512)  # the label in the parameter section
    hostile = tmp_path / "hostile.c3d"
    hostile.write_bytes(data[:at] + b"\x1b[2J" + data[at + 4 :])
    shown = ""
    for args in (["gaps", hostile], ["fill", hostile, "-o", tmp_path / "o.c3d", "--method", "linear"]):
        p = run_cli(*args)
        assert p.returncode == 0, p.stderr
        assert "\x1b" not in p.stdout + p.stderr, args
        shown += p.stdout
    assert "\\x1b[2J" in shown
