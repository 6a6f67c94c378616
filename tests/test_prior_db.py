"""The prior database on disk: survives reload, grows without rebuilding, refuses bad takes clearly."""

from __future__ import annotations

import argparse
import hashlib
import json

import numpy as np
import pytest

from mocapfill_gui.cli import prior_cmd
from mocapfill_gui.core.take import file_sha256
from mocapfill_gui.engine.prior.database import PriorError, build_database
from mocapfill_gui.engine.prior.storage import add_to_database, load_database, save_database


def _digest(folder):
    return {
        p.name: (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
        for p in sorted(folder.rglob("*.npy"))
    }


def test_build_save_reload_and_incremental_add(take_path, tmp_path):
    src = take_path("85_02.c3d")
    db = build_database([src])
    assert db.labels and len(db.labels) == 41 and db.cluster == ("LFWT", "RFWT", "LBWT", "RBWT")
    save_database(db, tmp_path / "db")
    meta = json.loads((tmp_path / "db" / "manifest.json").read_text())
    assert meta["chunks"][0]["sha256"] == file_sha256(src)

    again = load_database(tmp_path / "db")
    assert isinstance(again.chunks[0].pose, np.memmap)
    assert np.array_equal(np.asarray(again.chunks[0].pose), db.chunks[0].pose, equal_nan=True)
    assert np.array_equal(np.asarray(again.chunks[0].vel), db.chunks[0].vel, equal_nan=True)
    assert again.n_frames == 810

    old_chunk = tmp_path / "db" / "chunks" / again.chunks[0].folder
    before = _digest(old_chunk)
    grown, new = add_to_database(tmp_path / "db", [take_path("01_01.c3d")])
    assert len(new) == 1 and grown.n_frames == 810 + 2751
    assert _digest(old_chunk) == before  # the old arrays were not rewritten
    reloaded = load_database(tmp_path / "db")
    assert [c.name for c in reloaded.chunks] == ["85_02", "01_01"]
    assert reloaded.info()["frames"] == 3561
    # the extra marker RBAC-1 of 01_01 (missing 99.7 %) is not a column; others are NaN-free where seen
    assert "RBAC-1" not in reloaded.labels

    # adding the same take twice is refused as a duplicate, not stored twice
    _, dup = add_to_database(tmp_path / "db", [take_path("01_01.c3d")])
    assert dup == [] and load_database(tmp_path / "db").n_frames == 3561


def test_velocities_are_stored_with_poses(take_path):
    db = build_database([take_path("85_02.c3d")])
    c = db.chunks[0]
    v = np.gradient(c.pose.astype(np.float64), 1 / c.rate, axis=0)
    assert np.nanmax(np.abs(v - c.vel)) < 1e-2 * np.nanmax(np.abs(v))
    assert c.acc.shape == c.pose.shape and c.present.dtype == bool


def test_mismatched_marker_set_is_named(take_path, vendor_path):
    with pytest.raises(
        PriorError, match=r"Vicon\.c3d: the database uses the CMU 41-marker set; this file shares 1 of its 41"
    ):
        build_database([take_path("85_02.c3d"), vendor_path("Vicon.c3d")])


def test_missing_and_empty_sources(tmp_path, take_path):
    with pytest.raises(PriorError, match="no such file"):
        build_database([tmp_path / "nope.c3d"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(PriorError, match=r"contains no \.c3d files"):
        build_database([tmp_path / "empty"])
    bad = tmp_path / "bad.c3d"
    bad.write_text("frame,x,y,z\n1,2,3,4\n")
    with pytest.raises(PriorError, match=r"bad\.c3d"):
        build_database([take_path("85_02.c3d"), bad])
    with pytest.raises(PriorError, match="not a prior database"):
        load_database(tmp_path)


def test_folder_sources_skip_unfit_takes_with_reason(tmp_path, take_path, vendor_path):
    folder = tmp_path / "mixed"
    folder.mkdir()
    (folder / "a.c3d").symlink_to(take_path("85_02.c3d"))
    (folder / "b.c3d").symlink_to(vendor_path("Optotrak.c3d"))
    db = build_database([folder])
    assert [c.name for c in db.chunks] == ["a"]
    assert len(db.skipped) == 1 and "b.c3d" in db.skipped[0] and "this file shares" in db.skipped[0]


def test_cli_build_add_info_and_error(tmp_path, take_path, vendor_path, capsys):
    def run(*argv):
        parser = argparse.ArgumentParser()
        prior_cmd.configure(parser.add_subparsers(dest="command").add_parser("prior"))
        return prior_cmd.run(parser.parse_args(list(argv)))

    out = tmp_path / "cli-db"
    assert run("prior", "build", str(take_path("85_02.c3d")), "-o", str(out)) == 0
    assert run("prior", "add", str(out), str(vendor_path("Vicon.c3d"))) == 1
    err = capsys.readouterr().err
    assert "Vicon.c3d" in err and "this file shares" in err
    assert run("prior", "info", str(out)) == 0
    assert "810 frames" in capsys.readouterr().out
    assert run("prior", "info", str(tmp_path / "none")) == 1
