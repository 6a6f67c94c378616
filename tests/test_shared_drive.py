"""On a lab's shared drive: what one technician writes, colleagues can read.

Every file mocapfill writes (prior database manifest and arrays, review autosave, exported
take) gets the mode the user's umask gives any new file, and stays atomic. A database built by
one user is then opened by another (uid 65534, "nobody"), where this machine lets that user run
the test's Python at all.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NOBODY = 65534

WRITE_ALL = textwrap.dedent("""
    import shutil, sys
    from pathlib import Path
    import numpy as np
    from mocapfill_gui.core.export import export_take
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import GapFill
    from mocapfill_gui.engine.fill_meta import Family, MethodRef
    from mocapfill_gui.review.session import ACCEPTED, Decide, History, SetCandidates
    from mocapfill_gui.review.store import open_session
    from mocapfill_gui.engine.prior.database import build_database
    from mocapfill_gui.engine.prior.storage import save_database

    shared = Path(sys.argv[1])
    take_file = shared / "take.c3d"
    shutil.copy(sys.argv[2], take_file)
    save_database(build_database([sys.argv[3]]), shared / "prior_db")
    take = load_take(take_file)
    session, store, _, _ = open_session(take)
    h = History(session)
    g = session.gaps[0]
    h.push(SetCandidates(session, [GapFill(g, np.full((g.frames, 3), 100.0), MethodRef.of("linear", Family.CLASSIC))]))
    h.push(Decide(session, [g], ACCEPTED))
    export_take(take, session.accepted_fills(), shared / "cleaned.c3d")
    store.close()
""")


def _write_everything(folder: Path, take_path, umask: int) -> None:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    cmd = [sys.executable, "-c", WRITE_ALL, str(folder), str(take_path("01_01.c3d")), str(take_path("85_02.c3d"))]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, umask=umask, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]


@pytest.mark.slow
@pytest.mark.parametrize("umask", [0o022, 0o027, 0o002])
def test_every_written_file_gets_the_users_umask(take_path, tmp_path, umask):
    shared = tmp_path / "shared"
    shared.mkdir()
    _write_everything(shared, take_path, umask)
    files = [p for p in shared.rglob("*") if p.is_file() and p.name != "take.c3d"]
    names = {p.name for p in files}
    assert {"manifest.json", "pose.npy", "cleaned.c3d", "review.lock"} <= names
    assert any(n.startswith("review-") and n.endswith(".json") for n in names)
    assert any(n.startswith("cand-") and n.endswith(".npz") for n in names)
    assert not [n for n in names if ".tmp" in n]  # atomic: no temporaries left
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, (p, oct(p.stat().st_mode))
    for d in [p for p in shared.rglob("*") if p.is_dir()]:
        assert stat.S_IMODE(d.stat().st_mode) == 0o777 & ~umask, (d, oct(d.stat().st_mode))


def _nobody_can_run_python() -> str:
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "needs root to run a process as another user"
    try:
        p = subprocess.run(
            [sys.executable, "-c", "import mocapfill_gui.engine.prior.storage"],
            user=NOBODY,
            group=NOBODY,
            extra_groups=[],
            capture_output=True,
            cwd="/",
            env=dict(os.environ, PYTHONPATH=str(REPO), HOME="/"),
        )
    except OSError as e:  # e.g. the interpreter lives in root's 0700 home
        return f"user {NOBODY} cannot run {sys.executable}: {e}"
    return "" if p.returncode == 0 else f"user {NOBODY} cannot run this Python or read the code: {p.stderr[-200:]}"


@pytest.mark.slow
def test_a_database_built_by_one_user_is_opened_by_another(take_path):
    why = _nobody_can_run_python()
    if why:
        pytest.skip(why)
    shared = Path(tempfile.mkdtemp(prefix="mocapfill-shared-"))  # outside pytest's 0700 folder
    try:
        shared.chmod(0o755)
        _write_everything(shared, take_path, 0o022)
        code = "import sys; from mocapfill_gui.engine.prior.storage import load_database as f\n"
        code += "print(len(f(sys.argv[1]).chunks))"
        p = subprocess.run(
            [sys.executable, "-c", code, str(shared / "prior_db")],
            user=NOBODY,
            group=NOBODY,
            extra_groups=[],
            capture_output=True,
            text=True,
            cwd="/",
            env=dict(os.environ, PYTHONPATH=str(REPO), HOME="/"),
        )
        assert p.returncode == 0 and p.stdout.strip() == "1", p.stderr
    finally:
        shutil.rmtree(shared, ignore_errors=True)
