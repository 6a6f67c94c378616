"""Every output path of a command is checked before the first take is read, resolved as the file
system resolves it: a report never lands on a source take, two outputs of one command are never
one file, a batch's output inside its source is never read back as source, and a failure late in
a command leaves none of its outputs."""

from __future__ import annotations

import errno
import json
import os

import pytest

from fuzz.hostile import copy_take, fifo, no_traceback, run_cli
from mocapfill_gui.cli.batch_run import discover
from mocapfill_gui.core import files

SMALL = "Vicon_25Hz_upper_body.c3d"  # 125 kB, 23 markers with real gaps: quick to read and fill


@pytest.fixture
def source(tmp_path, vendor_path):
    """``tmp_path/src/take_0.c3d``, a copy of a small real take."""
    return copy_take(vendor_path(SMALL), tmp_path / "src", "take_0.c3d")


def _leftovers(folder):
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp") or ".tmp." in p.name)


# -- batch: the report ---------------------------------------------------------------------------


@pytest.mark.parametrize("extra", [[], ["--overwrite"]])
def test_batch_report_on_a_source_take_is_refused_and_the_take_is_kept(tmp_path, source, extra):
    before = source.read_bytes()
    out = tmp_path / "out"
    code, _, err = run_cli("batch", source.parent, "-o", out, "--report", source, "--method", "linear",
                           "--workers", "1", *extra)  # fmt: skip
    assert code == 2 and str(source) in err and "source take" in err and no_traceback(err), err
    assert source.read_bytes() == before and not (source.parent / "take_0.csv").exists()
    assert not out.exists()  # refused before anything was made


def test_batch_report_on_an_output_take_or_named_like_its_csv_is_refused(tmp_path, source):
    out = tmp_path / "out"
    for report, words in ((out / "take_0.c3d", "output take"), (tmp_path / "r.csv", "CSV")):
        code, _, err = run_cli("batch", source.parent, "-o", out, "--report", report, "--workers", "1")
        assert code == 2 and words in err and no_traceback(err), err
        assert not out.exists() and not report.exists()


def test_batch_report_replaces_a_file_it_did_not_write_only_with_overwrite(tmp_path, source):
    mine = tmp_path / "notes.json"
    mine.write_text('{"my": "notes"}')
    code, _, err = run_cli("batch", source.parent, "-o", tmp_path / "out", "--report", mine, "--workers", "1")
    assert code == 1 and str(mine) in err and "--overwrite" in err and no_traceback(err), err
    assert mine.read_text() == '{"my": "notes"}' and not (tmp_path / "out").exists()


# -- batch: the output folder --------------------------------------------------------------------


def test_outputs_inside_a_source_are_never_read_as_sources_however_spelled(tmp_path, source):
    src = source.parent
    (src / "sub").mkdir()
    copy_take(source, src / "out", "take_0.c3d")  # what an earlier run wrote
    link = tmp_path / "link"
    link.symlink_to(src)
    spellings = [([src], src / "sub" / ".." / "out"), ([src], link / "out"), ([link], src / "out"),
                 ([src / "sub" / ".."], src / "out")]  # fmt: skip
    for sources, out in spellings:
        jobs = discover(sources, out.absolute())
        assert [j.rel for j in jobs] == ["take_0.c3d"], (sources, out, [j.rel for j in jobs])


def test_batch_output_folder_that_is_a_source_or_would_replace_a_source_is_refused(tmp_path, source):
    before = source.read_bytes()
    for args in ([source.parent, "-o", source.parent / "sub" / ".."], [source, "-o", source.parent]):
        code, _, err = run_cli("batch", *args, "--method", "linear", "--workers", "1", "--overwrite")
        assert code == 2 and str(source.parent) in err and no_traceback(err), err
        assert source.read_bytes() == before


def test_batch_checks_every_output_path_before_the_first_take(tmp_path, source):
    afile = tmp_path / "afile"
    afile.write_text("not a folder")
    folder = tmp_path / "folder"
    folder.mkdir()
    out = tmp_path / "out"
    cases = [
        (["-o", afile / "sub"], str(afile), "is a file"),
        (["-o", out, "--report", tmp_path / "missing" / "r.json"], str(tmp_path / "missing"), "does not exist"),
        (["-o", out, "--report", folder], str(folder), "is a folder"),
    ]
    for args, where, words in cases:
        code, _, err = run_cli("batch", source.parent, *args, "--method", "linear", "--workers", "1")
        assert code == 1 and where in err and words in err and no_traceback(err), err
        assert not out.exists()  # no take was read: the batch did not start


def test_batch_reports_every_c3d_entry_that_is_not_a_take_file(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "offline.c3d").symlink_to(tmp_path / "unmounted" / "take.c3d")
    (src / "loop.c3d").symlink_to(src / "loop.c3d")
    fifo(src / "pipe.c3d")
    (src / "dir.c3d").mkdir()
    out = tmp_path / "out"
    code, _, err = run_cli("batch", src, "-o", out, "--workers", "1")
    assert code == 1 and no_traceback(err), err
    report = json.loads((out / "mocapfill-batch-report.json").read_text())
    failed = {t["take"]: t["error"] for t in report["takes"] if t["status"] == "failed"}
    assert set(failed) == {"offline.c3d", "loop.c3d", "pipe.c3d", "dir.c3d"}, failed
    assert "does not exist" in failed["offline.c3d"] and "loops" in failed["loop.c3d"]
    assert "named pipe" in failed["pipe.c3d"] and "folder" in failed["dir.c3d"]
    assert report["summary"]["failed"] == 4 and report["summary"]["takes"] == 4


@pytest.mark.slow
def test_a_batch_with_bad_entries_fills_the_good_takes_and_lists_the_bad(tmp_path, source):
    fifo(source.parent / "pipe.c3d")
    out = tmp_path / "out"
    code, _, err = run_cli("batch", source.parent, "-o", out, "--method", "linear", "--workers", "1")
    report = json.loads((out / "mocapfill-batch-report.json").read_text())
    status = {t["take"]: t["status"] for t in report["takes"]}
    assert code == 1 and status == {"take_0.c3d": "filled", "pipe.c3d": "failed"}, err
    assert (out / "take_0.c3d").is_file()


# -- fill and export: two outputs, one path; a late failure --------------------------------------


@pytest.mark.parametrize("extra", [[], ["--overwrite"]])
def test_fill_refuses_a_report_at_its_output_or_its_input(tmp_path, source, extra):
    x = tmp_path / "x.c3d"
    for report in (x, tmp_path / "sub" / ".." / "x.c3d", source):
        (tmp_path / "sub").mkdir(exist_ok=True)
        before = source.read_bytes()
        code, _, err = run_cli("fill", source, "-o", x, "--report", report, "--method", "linear", *extra)
        assert code == 2 and "same file" in err and no_traceback(err), err
        assert not x.exists() and source.read_bytes() == before
    x.write_bytes(b"keep")
    code, _, err = run_cli("fill", source, "-o", x, "--report", x, "--method", "linear", *extra)
    assert code == 2 and x.read_bytes() == b"keep"


@pytest.mark.parametrize("extra", [[], ["--overwrite"]])
def test_export_refuses_two_outputs_at_one_path(tmp_path, source, extra):
    p = tmp_path / "p.out"
    for args in (["--trc", p, "--csv", p], ["--csv", p, "--c3d", tmp_path / "." / "p.out"], ["--trc", source]):
        code, _, err = run_cli("export", source, *args, *extra)
        assert code == 2 and "same file" in err and no_traceback(err), err
        assert not p.exists()
    p.write_bytes(b"keep")
    code, _, err = run_cli("export", source, "--trc", p, "--csv", p, *extra)
    assert code == 2 and p.read_bytes() == b"keep"


def test_fill_report_into_a_folder_marked_read_only_is_refused_before_the_take_is_read(tmp_path, source):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    out = tmp_path / "o.c3d"
    try:
        code, _, err = run_cli("fill", source, "-o", out, "--report", ro / "r.json", "--method", "linear")
    finally:
        ro.chmod(0o755)
    assert code == 1 and str(ro) in err and "cannot be written" in err and no_traceback(err), err
    assert not out.exists() and not (ro / "r.json").exists()


def _fail_publishing(monkeypatch, suffix: str):
    """The file system refuses the output ending in ``suffix`` as it is put in place (a full disk)."""
    real = files.publish

    def publish(tmp, target, overwrite):
        if str(target).endswith(suffix):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(tmp, target, overwrite)

    monkeypatch.setattr(files, "publish", publish)


def test_a_fill_whose_report_fails_last_leaves_no_cleaned_take(tmp_path, source, monkeypatch):
    _fail_publishing(monkeypatch, ".json")
    out, report = tmp_path / "o.c3d", tmp_path / "r.json"
    code, _, err = run_cli("fill", source, "-o", out, "--report", report, "--method", "linear")
    assert code == 1 and str(report) in err and no_traceback(err), err
    assert not out.exists() and not report.exists() and not _leftovers(tmp_path)


def test_an_export_whose_last_output_fails_leaves_none_of_them(tmp_path, source, monkeypatch):
    _fail_publishing(monkeypatch, ".c3d")
    trc, csv, c3d = tmp_path / "o.trc", tmp_path / "o.csv", tmp_path / "o.c3d"
    code, _, err = run_cli("export", source, "--trc", trc, "--csv", csv, "--c3d", c3d)
    assert code == 1 and str(c3d) in err and no_traceback(err), err
    assert not trc.exists() and not csv.exists() and not c3d.exists() and not _leftovers(tmp_path)
