"""Many small takes through one guarded reader child: the same takes and errors as one load each,
far fewer children, each file still held to its own memory and time bounds, and progress that is
said off a terminal too (10,000 prior files had started one child each, silently)."""

from __future__ import annotations

import shutil
import sys
import textwrap

import numpy as np
import pytest

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.loading import batch as load_batch
from mocapfill_gui.core.loading import guard as load_guard
from mocapfill_gui.core.take import load_take

# a child that reads as the real one does, except that a file named hog* allocates without
# bound and one named slow* never finishes: the parent's per-file watch must catch both
FAKE_CHILD = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from mocapfill_gui.core.loading import child as load_child

    real = load_child.parse_take

    def parse(path: Path):
        if path.name.startswith("hog"):
            heap = []
            while True:
                heap.append(bytearray(32 * 2**20))
                time.sleep(0.005)
        if path.name.startswith("slow"):
            time.sleep(3600)
        return real(path)

    load_child.parse_take = parse
    sys.exit(load_child.main(sys.argv[1:]))
""")


@pytest.fixture
def children(monkeypatch):
    """Counts the reader children started (and, with ``fake=True``, starts the fake child)."""
    started: list[list[str]] = []
    real = load_guard.child_command

    class Counter:
        fake = False

        def __call__(self, args):
            started.append(args)
            return [sys.executable, "-c", FAKE_CHILD, *args] if self.fake else real(args)

        @property
        def count(self) -> int:
            return len(started)

    counter = Counter()
    monkeypatch.setattr(load_guard, "child_command", counter)
    return counter


def _folder(tmp_path, take_path, names):
    for n in names:
        shutil.copy(take_path("85_02.c3d"), tmp_path / n)
    return [tmp_path / n for n in names]


@pytest.mark.slow
def test_many_small_takes_share_one_child_and_read_as_alone(take_path, tmp_path, children):
    files = _folder(tmp_path, take_path, [f"t{i}.c3d" for i in range(8)])
    files[3].write_bytes(files[3].read_bytes()[:3000])  # truncated
    files.insert(5, tmp_path / "missing.c3d")
    seen = []
    got = list(load_batch.load_takes(files, progress=lambda done, total, p: seen.append((done, total, p))))
    assert children.count == 1
    assert [i for i, _ in got] == list(range(len(files)))
    assert seen == [(i + 1, len(files), f) for i, f in enumerate(files)]
    for (_, answer), path in zip(got, files):
        try:
            alone = load_take(path)
        except TakeError as e:
            assert isinstance(answer, TakeError) and answer.problem == e.problem and str(path) in str(answer)
            continue
        assert not isinstance(answer, TakeError), answer
        assert np.array_equal(answer.positions, alone.positions, equal_nan=True)
        assert answer.labels == alone.labels and answer.sha256 == alone.sha256 and answer.rate == alone.rate


def test_batches_are_bounded_and_large_files_read_alone(take_path, tmp_path, children, monkeypatch):
    monkeypatch.setattr(load_batch, "BATCH_FILES", 3)
    files = _folder(tmp_path, take_path, [f"t{i}.c3d" for i in range(7)])
    monkeypatch.setattr(load_batch, "SMALL_FILE_BYTES", files[0].stat().st_size - 1)  # every file is "large"
    assert all(not isinstance(a, TakeError) for _, a in load_batch.load_takes(files[:2]))
    assert children.count == 2
    monkeypatch.setattr(load_batch, "SMALL_FILE_BYTES", 8 * 2**20)
    assert all(not isinstance(a, TakeError) for _, a in load_batch.load_takes(files))
    assert children.count == 2 + 3  # 3 + 3 + 1


def test_a_file_over_its_bounds_costs_only_itself(take_path, tmp_path, children):
    children.fake = True
    files = _folder(tmp_path, take_path, ["a.c3d", "hog.c3d", "b.c3d", "slow.c3d", "c.c3d"])
    got = dict(load_batch.load_takes(files, timeout=4))
    assert isinstance(got[1], TakeError) and "MB of memory" in got[1].problem and str(files[1]) in str(got[1])
    assert isinstance(got[3], TakeError) and "did not finish within 4 s" in got[3].problem
    for i in (0, 2, 4):
        assert not isinstance(got[i], TakeError), got[i]
    assert children.count == 3  # a fresh child after each file that had to be ended


def test_cancel_ends_the_reading_child(take_path, tmp_path, children):
    children.fake = True
    files = _folder(tmp_path, take_path, ["a.c3d", "slow.c3d", "b.c3d"])
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 5

    with pytest.raises(load_batch.LoadCancelled):
        list(load_batch.load_takes(files, timeout=60, cancel=cancel))


def test_prior_files_are_read_in_shared_children_with_plain_progress(take_path, tmp_path, children, capsys):
    from mocapfill_gui.cli.fill_cmd import _Progress
    from mocapfill_gui.engine.prior.database import build_database

    prior = tmp_path / "prior"
    prior.mkdir()
    _folder(prior, take_path, [f"p{i}.c3d" for i in range(6)])
    shutil.copy(take_path("85_12.c3d"), prior / "q.c3d")
    progress = _Progress()
    progress.PLAIN_EVERY_S = 0.0  # a line per report, so every one can be checked
    progress.tty = False
    db = build_database([prior], progress=progress)
    assert children.count == 2  # the first file read alone for the database's layout, then one for all seven
    assert [c.name for c in db.chunks] == ["p0", "q"]  # p1..p5 are the same take as p0
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(" (")[0].split("% ")[1] for ln in lines] == [f"read prior take {k} of 7" for k in range(1, 8)]
    assert all(ln.startswith("mocapfill: ") and "\r" not in ln for ln in lines)


def test_cli_fill_says_it_reads_the_prior_off_a_terminal(take_path, tmp_path):
    from helpers import run_cli, write_with_gaps

    prior = tmp_path / "prior"
    prior.mkdir()
    _folder(prior, take_path, [f"p{i}.c3d" for i in range(3)])
    t = load_take(take_path("85_12.c3d"))
    cut = write_with_gaps(t, [(t.canonical.index("LWRA"), 300, 360)], tmp_path / "cut.c3d")
    p = run_cli("fill", cut, "-o", tmp_path / "o.c3d", "--method", "prior", "--prior", prior)
    assert p.returncode == 0, p.stderr
    assert "prior database: read prior take 1 of 3 (p0.c3d)" in p.stderr and "\r" not in p.stderr
