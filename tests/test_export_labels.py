"""Marker labels that would break a text file: tabs, line breaks and other separators are written
escaped (``\\xNN``, ``\\uNNNN``) so every TRC/CSV column keeps its own name, and CSV cells a
spreadsheet would run as a formula (``=``, ``+``, ``-``, ``@`` first) are written as text."""

from __future__ import annotations

import csv
import dataclasses
import io

import pytest

from fuzz.hostile import no_traceback, relabel, run_cli
from mocapfill_gui.core.export_text import export_text
from mocapfill_gui.core.take import canonical_label, load_take

SMALL = "Vicon_25Hz_upper_body.c3d"
ODD = {"LFHD": b"L\tHD", "RFHD": b"R\rHD", "LSHO": b"L\nHO", "RSHO": b"R\x0cHO", "CLAV": b"C\x1cAV",
       "LELB": b"L\x85LB"}  # fmt: skip
ESCAPED = {"LFHD": "L\\x09HD", "RFHD": "R\\x0dHD", "LSHO": "L\\x0aHO", "RSHO": "R\\x0cHO", "CLAV": "C\\x1cAV",
           "LELB": "L\\x85LB"}  # fmt: skip
FORMULAS = {"STRN": b"=1+1", "LBHD": b"+A1B", "RBHD": b"-5B4", "T10": b"@x1"}


def trc_names(path) -> list[str]:
    line = path.read_text(encoding="utf-8").split("\n")[3].split("\t")
    return line[2::3]


def csv_header(path) -> list[str]:
    return next(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))


def test_labels_with_tabs_and_line_breaks_keep_every_column_named(tmp_path, vendor_path):
    src = vendor_path(SMALL)
    odd = relabel(src, tmp_path / "odd.c3d", ODD)
    labels = load_take(src).labels
    trc, out_csv = tmp_path / "o.trc", tmp_path / "o.csv"
    code, _out, err = run_cli("export", odd, "--trc", trc, "--csv", out_csv)
    assert code == 0 and no_traceback(err), err
    expected = [ESCAPED.get(lab, lab) for lab in labels]
    assert trc_names(trc) == expected
    lines = trc.read_text(encoding="utf-8").split("\n")
    assert all(len(row.split("\t")) == 2 + 3 * len(labels) for row in lines[6:-1]) and len(lines[6:-1]) == 670
    header = csv_header(out_csv)
    assert header[3::3] == [f"{name}_x (mm)" for name in expected]
    assert len(list(csv.reader(io.StringIO(out_csv.read_text(encoding="utf-8"))))) == 1 + 670


@pytest.fixture(scope="module")
def small_take():
    from conftest import VENDORS, data_file

    return load_take(data_file(VENDORS, SMALL))


@pytest.mark.parametrize("char", ["\r", "\n", "\x0c", "\x1c", "\x85", "\u2028", "\u2029", "\t", "\x00"])
def test_any_line_breaking_or_control_character_in_a_label_is_escaped(tmp_path, small_take, char):
    take = small_take
    labels = [f"A{char}B", *take.labels[1:]]
    odd = dataclasses.replace(take, labels=labels, canonical=[canonical_label(s) for s in labels])
    shown = f"A\\x{ord(char):02x}B" if ord(char) < 0x100 else f"A\\u{ord(char):04x}B"
    r = export_text(odd, {}, tmp_path / "o.trc", "trc")
    assert r.markers == 23 and trc_names(tmp_path / "o.trc")[0] == shown
    export_text(odd, {}, tmp_path / "o.csv", "csv")
    assert csv_header(tmp_path / "o.csv")[3] == f"{shown}_x (mm)"


def test_two_labels_that_escape_to_one_name_are_refused_naming_them(tmp_path, small_take):
    from mocapfill_gui.core.errors import ExportError

    take = small_take
    labels = ["A\tB", "A\\x09B", *take.labels[2:]]
    odd = dataclasses.replace(take, labels=labels, canonical=labels)
    with pytest.raises(ExportError, match="same name") as e:
        export_text(odd, {}, tmp_path / "o.csv", "csv")
    assert "A\\x09B" in str(e.value) and not (tmp_path / "o.csv").exists()


def test_csv_cells_that_a_spreadsheet_would_run_are_written_as_text(tmp_path, vendor_path):
    src = vendor_path(SMALL)
    odd = relabel(src, tmp_path / "odd.c3d", FORMULAS)
    code, _, err = run_cli("export", odd, "--csv", tmp_path / "o.csv", "--trc", tmp_path / "o.trc")
    assert code == 0, err
    header = csv_header(tmp_path / "o.csv")
    assert not [c for c in header if c and c[0] in "=+-@"], header
    assert "'=1+1_x (mm)" in header and "'-5B4_z (mm)" in header
    assert "=1+1" in trc_names(tmp_path / "o.trc")  # TRC is not a spreadsheet format: the name as it is
    rows = list(csv.reader(io.StringIO((tmp_path / "o.csv").read_text())))[1:]
    assert any(c.startswith("-") for row in rows for c in row)  # negative numbers stay numbers


def test_the_batch_reports_csv_writes_formula_like_text_as_text(tmp_path):
    from mocapfill_gui.cli import batch_report
    from mocapfill_gui.cli.batch_job import TakeResult

    row = {"take": "=cmd|' /C calc'!A0", "marker": "=HYPERLINK(x)", "label": "@SUM(1)", "subject": "+x",
           "first_frame": -3, "quality": -1.5}  # fmt: skip
    r = TakeResult("=cmd|' /C calc'!A0", "/s/a.c3d", "/o/a.c3d", "filled", 1.0, 1, 1, "-bad", [row])
    doc = batch_report.document([r], 1, False, {})
    batch_report.write(tmp_path / "r.json", doc)
    cells = [c for row in csv.reader(io.StringIO((tmp_path / "r.csv").read_text())) for c in row]
    assert not [c for c in cells if c and (c[0] in "=+@" or (c[0] == "-" and not c[1:2].isdigit()))], cells
    assert "-3" in cells and "-1.5" in cells
