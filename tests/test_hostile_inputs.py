"""Inputs a user or a folder supplies that are not what they seem: a review lock that is a link or
a folder, special and empty files in a prior database, a label map without end, a scheduler
address that leads nowhere, a take cut at a frame boundary. Each ends in a clear message naming
the file (exit 1, or 2 for a bad option), never a traceback or a hang, and touches nothing else."""

from __future__ import annotations

import shutil

import pytest

from fuzz.hostile import copy_take, deep_json, fifo, no_traceback, run_cli, run_cli_process
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import load_take
from mocapfill_gui.review.store import open_session

SMALL = "Vicon_25Hz_upper_body.c3d"
KISTLER_CUT = 636416  # header + 1984 of Kistler.c3d's 3969 frames: the cut ends on a frame and a block


# -- the review lock -----------------------------------------------------------------------------


@pytest.fixture
def reviewed(tmp_path, vendor_path, isolated_data):
    """A take copy with a saved review: (take path, the review folder)."""
    path = copy_take(vendor_path(SMALL), tmp_path / "take")
    take = load_take(path)
    session, store, _, _ = open_session(take)
    session.autosave(session)
    store.close()
    return path, store.folder


@pytest.mark.parametrize("kind", ["symlink", "folder", "fifo"])
def test_a_review_lock_that_is_not_a_file_gives_no_writer_and_touches_nothing(tmp_path, reviewed, kind):
    path, folder = reviewed
    lock = folder / "review.lock"
    lock.unlink()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    if kind == "symlink":
        lock.symlink_to(victim)
    elif kind == "folder":
        lock.mkdir()
    else:
        fifo(lock)
    code, _out, err = run_cli("export", path, "--csv", tmp_path / "o.csv")  # only reads the review
    assert code == 0 and no_traceback(err), err
    _session, store, _, _ = open_session(load_take(path))  # a headless open
    try:
        assert store.read_only and "review.lock" in store.holder.describe()
        assert {"symlink": "symbolic link", "folder": "folder", "fifo": "named pipe"}[kind] in store.holder.describe()
    finally:
        store.close()
    assert victim.read_text() == "precious"
    assert lock.is_symlink() if kind == "symlink" else lock.exists()


# -- prior databases -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built_db(tmp_path_factory):
    from conftest import TAKES, data_file
    from mocapfill_gui.engine.prior.database import build_database
    from mocapfill_gui.engine.prior.storage import save_database

    folder = tmp_path_factory.mktemp("db")
    src = copy_take(data_file(TAKES, "85_02.c3d"), folder / "src")
    return save_database(build_database([src]), folder / "db").path


@pytest.fixture
def db(built_db, tmp_path):
    return shutil.copytree(built_db, tmp_path / "db")


def _fill_with_prior(tmp_path, take_path, db):
    """A fill of 85_02 with a gap cut into its left wrist, from the prior ``db`` alone."""
    from helpers import write_with_gaps

    t = load_take(take_path("85_02.c3d"))
    take = write_with_gaps(t, [(t.canonical.index("LWRA"), 100, 130)], tmp_path / "cut.c3d")
    return ["fill", take, "-o", tmp_path / "o.c3d", "--method", "prior", "--prior", db, "--no-self-prior"]


@pytest.mark.parametrize("command", ["verify", "info", "fill"])
def test_a_fifo_in_a_prior_database_is_reported_not_waited_on(tmp_path, take_path, db, command):
    acc = fifo(db / "chunks" / "00000" / "acc.npy")
    args = _fill_with_prior(tmp_path, take_path, db) if command == "fill" else ["prior", command, db]
    p = run_cli_process(*args, timeout=120)
    assert p.returncode == 1 and str(acc) in p.stderr and "named pipe" in p.stderr, p.stderr
    assert no_traceback(p.stderr) and not (tmp_path / "o.c3d").exists()


@pytest.mark.parametrize("command", ["verify", "info", "fill"])
def test_an_empty_array_in_a_prior_database_is_reported(tmp_path, take_path, db, command):
    acc = db / "chunks" / "00000" / "acc.npy"
    acc.write_bytes(b"")
    args = _fill_with_prior(tmp_path, take_path, db) if command == "fill" else ["prior", command, db]
    code, _, err = run_cli(*args)
    assert code == 1 and str(acc) in err and "empty" in err and no_traceback(err), err
    assert not (tmp_path / "o.c3d").exists()


def test_a_manifest_that_is_a_fifo_is_reported(db):
    fifo(db / "manifest.json")
    p = run_cli_process("prior", "info", db, timeout=120)
    assert p.returncode == 1 and "manifest.json" in p.stderr and "named pipe" in p.stderr, p.stderr


def test_a_database_lock_that_is_a_link_is_never_followed(tmp_path, db, take_path):
    victim = tmp_path / "elsewhere" / "victim"
    (db / ".lock").unlink(missing_ok=True)
    (db / ".lock").symlink_to(victim)  # dangling: following it would create a file outside the database
    code, _, err = run_cli("prior", "add", db, copy_take(take_path("85_12.c3d"), tmp_path / "more"))
    assert code == 1 and ".lock" in err and "symbolic link" in err and no_traceback(err), err
    assert not victim.exists() and not victim.parent.exists()


# -- label maps ----------------------------------------------------------------------------------


@pytest.fixture
def a_take(tmp_path, vendor_path):
    return copy_take(vendor_path(SMALL), tmp_path / "take")


def test_a_label_map_nested_without_end_is_a_clear_error(tmp_path, a_take):
    deep = tmp_path / "deep.json"
    deep.write_text("{" + '"a": ' + deep_json(200_000) + "}")
    for command in (["fill", a_take, "-o", tmp_path / "o.c3d"], ["evaluate", a_take]):
        code, _, err = run_cli(*command, "--label-map", deep)
        assert code == 1 and str(deep) in err and "nested" in err and no_traceback(err), err
    assert not (tmp_path / "o.c3d").exists()


def test_a_label_map_of_one_long_line_or_an_array_is_a_short_clear_error(tmp_path, a_take):
    for name, text in (("deep.txt", "[" * 200_000 + "]" * 200_000), ("long.txt", "A B " * 50_000)):
        bad = tmp_path / name
        bad.write_text(text)
        code, _, err = run_cli("fill", a_take, "-o", tmp_path / "o.c3d", "--label-map", bad)
        assert code == 1 and str(bad) in err and no_traceback(err) and len(err) < 400, err[:400]
    assert not (tmp_path / "o.c3d").exists()


def test_a_label_map_larger_than_any_label_map_is_refused_unread(tmp_path, a_take):
    big = tmp_path / "big.txt"
    big.write_text("".join(f"T{i} D{i}\n" for i in range(200_000)))  # 2.5 MB of pairs
    code, _, err = run_cli("fill", a_take, "-o", tmp_path / "o.c3d", "--label-map", big)
    assert code == 1 and str(big) in err and "larger than" in err and no_traceback(err), err


def test_a_label_map_that_is_a_device_is_refused_unread(tmp_path, a_take):
    p = run_cli_process("fill", a_take, "-o", tmp_path / "o.c3d", "--label-map", "/dev/zero", timeout=120,
                        memory_bytes=2 * 2**30)  # fmt: skip
    assert p.returncode == 1 and "/dev/zero" in p.stderr and "not a regular file" in p.stderr, p.stderr
    assert no_traceback(p.stderr)


# -- scheduler addresses -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "address, code, words",
    [
        ("tcp://127.0.0.1:1", 1, "no Dask scheduler answers"),
        ("127.0.0.1:99999", 2, "port"),
        ("nonsense://x", 2, "nonsense"),
        ("tcp://", 2, "host"),
    ],
)
@pytest.mark.parametrize("command", ["batch", "prior build"])
def test_a_bad_scheduler_address_is_refused_before_anything_is_created(tmp_path, a_take, address, code, words,
                                                                       command):  # fmt: skip
    out = tmp_path / "out"
    got, _, err = run_cli(*command.split(), a_take, "-o", out, "--scheduler", address)
    assert got == code and address in err and words in err and no_traceback(err), err
    assert not out.exists()


# -- takes cut at a frame boundary ---------------------------------------------------------------


@pytest.fixture
def cut_take(tmp_path, vendor_path):
    cut = tmp_path / "t.c3d"
    cut.write_bytes(vendor_path("Kistler.c3d").read_bytes()[:KISTLER_CUT])
    return cut


def test_a_take_cut_at_a_frame_boundary_is_refused_by_default(tmp_path, cut_take):
    before = cut_take.read_bytes()
    with pytest.raises(TakeError, match="truncated"):
        load_take(cut_take)
    out = tmp_path / "o.c3d"
    for command in (["fill", cut_take, "-o", out], ["gaps", cut_take], ["export", cut_take, "--csv", out]):
        code, _, err = run_cli(*command)
        assert code == 1 and str(cut_take) in err and "truncated" in err and "--accept-truncated" in err, err
        assert no_traceback(err) and not out.exists()
    assert cut_take.read_bytes() == before


def test_accept_truncated_reads_the_whole_frames_and_says_so(tmp_path, cut_take):
    take = load_take(cut_take, accept_truncated=True)
    assert take.n_frames == 1984 and any("truncated" in w and "1984" in w for w in take.layout.warnings)
    out = tmp_path / "o.c3d"
    exported = tmp_path / "e.c3d"
    for command in (["fill", cut_take, "-o", out], ["gaps", cut_take], ["export", cut_take, "--c3d", exported]):
        code, _, err = run_cli(*command, "--accept-truncated")
        assert code == 0 and "1984" in err and no_traceback(err), err
    assert out.is_file() and exported.is_file()


def test_a_take_cut_inside_a_frame_is_refused_and_accepted_only_when_asked(tmp_path, vendor_path):
    cut = tmp_path / "mid.c3d"
    cut.write_bytes(vendor_path("Kistler.c3d").read_bytes()[: KISTLER_CUT + 100])
    with pytest.raises(TakeError, match="truncated"):
        load_take(cut)
    assert load_take(cut, accept_truncated=True).n_frames == 1984


def test_the_optotrak_export_with_its_stale_count_still_opens(vendor_path):
    take = load_take(vendor_path("Optotrak.c3d"))  # states 1149 frames, holds 29, ends off a block
    assert take.n_frames == 29 and any("29 complete frames" in w for w in take.layout.warnings)


def test_a_batch_take_cut_at_a_frame_boundary_fails_unless_accepted(tmp_path, cut_take):
    from mocapfill_gui.cli.batch_job import BatchSettings, run_take
    from mocapfill_gui.engine.api import FillOptions

    out = tmp_path / "out"
    for accept, status in ((False, "failed"), (True, "filled")):
        settings = BatchSettings(options=FillOptions(method="linear"), accept_truncated=accept)
        r = run_take(str(cut_take), str(out / "t.c3d"), "t.c3d", str(out), settings)
        assert r.status == status, r.error
        if not accept:
            assert "truncated" in r.error and "--accept-truncated" in r.error and not (out / "t.c3d").exists()


def test_a_prior_source_cut_at_a_frame_boundary_is_skipped_with_its_reason(tmp_path, take_path):
    from mocapfill_gui.engine.prior.database import build_database

    good = copy_take(take_path("85_02.c3d"), tmp_path / "src")
    data = good.read_bytes()
    lay = load_take(good).layout
    frames = next(k for k in range(1, lay.n_frames) if (lay.data_offset + k * lay.frame_bytes) % 512 == 0)
    (tmp_path / "src" / "cut.c3d").write_bytes(data[: lay.data_offset + frames * lay.frame_bytes])
    db = build_database([tmp_path / "src"])
    assert len(db.chunks) == 1 and any("cut.c3d" in s and "truncated" in s for s in db.skipped), db.skipped


@pytest.mark.gui
def test_the_gui_opens_a_take_cut_at_a_frame_boundary_and_says_it_is_short(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take), gui_env.messages
    assert w.state.take.n_frames == 1984
    warn = [m for m in gui_env.messages if m[1] == "Take opened with warnings"]
    assert warn and "truncated" in warn[0][2] and "1984" in warn[0][2] and "3969" in warn[0][2]
