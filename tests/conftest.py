"""Shared fixtures: the real takes in ../shared/data (skipped with a reason when absent), the GUI
window and its environment, and the guards that keep tests independent of each other and of the
machine: engine caches cleared before every test, and nothing written into ../shared."""

from __future__ import annotations

import copy
import os
import shutil
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DATA = SHARED / "data"
TAKES = DATA / "takes"
VENDORS = DATA / "vendors"
ARTIFACTS = REPO / "tests" / "artifacts"

TAKE_FILES = ["01_01.c3d", "85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
# logs of the programs under test go beside the other test artifacts, never into the user's
# folder; one folder per pytest-xdist worker, so two processes never rotate one file
os.environ.setdefault("MOCAPFILL_LOG_DIR", str(ARTIFACTS / "logs" / os.environ.get("PYTEST_XDIST_WORKER", "main")))
VENDOR_FILES = sorted(p.name for p in VENDORS.glob("*.c3d")) if VENDORS.is_dir() else []


def data_file(folder: Path, name: str) -> Path:
    p = folder / name
    if not p.is_file():
        pytest.skip(f"real data not found: {p} (see ../shared/data/README.md)")
    return p


@pytest.fixture
def _data_copies(tmp_path_factory):
    """Copies of shared data files, made on first request, in a folder of the test's own
    (beside its tmp_path, so a test listing tmp_path sees only what it made)."""
    made: dict[Path, Path] = {}
    folder: list[Path] = []

    def copy(src: Path) -> Path:
        if src not in made:
            if not folder:
                folder.append(tmp_path_factory.mktemp("data"))
            dst = folder[0] / src.parent.name / src.name
            dst.parent.mkdir(exist_ok=True)
            made[src] = Path(shutil.copyfile(src, dst))
        return made[src]

    return copy


@pytest.fixture
def take_path(_data_copies):
    """``take_path(name)``: the test's own copy of ``../shared/data/takes/name``, to open, fill,
    review or export beside; the shared file itself is never handed out (nor written)."""
    return lambda name: _data_copies(data_file(TAKES, name))


@pytest.fixture
def vendor_path(_data_copies):
    """``vendor_path(name)``: the test's own copy of ``../shared/data/vendors/name``."""
    return lambda name: _data_copies(data_file(VENDORS, name))


@pytest.fixture(scope="session")
def _loaded_takes():
    return {}


@pytest.fixture
def shared_take(_loaded_takes, _data_copies):
    """``shared_take(name, folder=TAKES)``: the take read once per test process (the guarded
    read costs a child process), handed out as a deep copy whose ``path`` is the test's own copy
    of the file (same bytes, same sha256), so a test may change its arrays and write beside it."""
    from mocapfill_gui.core.take import load_take

    def get(name: str, folder: Path = TAKES):
        src = data_file(folder, name)
        if src not in _loaded_takes:
            _loaded_takes[src] = load_take(src)
        take = copy.deepcopy(_loaded_takes[src])
        take.path = _data_copies(src)
        return take

    return get


@pytest.fixture
def take_copy_in(tmp_path):
    """``take_copy_in(path, folder="takes")``: a copy of a take in ``tmp_path/folder`` (a folder
    the test may then mark read-only, say)."""

    def copy_to(path: Path, folder: str = "takes") -> Path:
        out = tmp_path / folder
        out.mkdir(parents=True, exist_ok=True)
        return Path(shutil.copyfile(path, out / Path(path).name))

    return copy_to


@pytest.fixture
def isolated_data(tmp_path, monkeypatch):
    """Review fallback folders under the test's own tmp_path, never the user's data folder."""
    monkeypatch.setenv("MOCAPFILL_DATA_DIR", str(tmp_path / "userdata"))


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def two_actors(tmp_path_factory):
    """(path, hidden, truth): a two-actor take composed from 01_01 (Ben) and HDM_mm (Anna); see
    helpers.compose_two_actors."""
    from helpers import compose_two_actors
    from mocapfill_gui.core.take import load_take

    a, b = data_file(TAKES, "01_01.c3d"), data_file(TAKES, "HDM_mm_01-02_03_120.c3d")
    folder = tmp_path_factory.mktemp("two_actors")
    return compose_two_actors(load_take(a), load_take(b), folder / "ben_and_anna.c3d")


# --- no test's path depends on the order the tests run in -------------------------------------


def _engine_caches():
    """Every cache the engine keeps across fills: module-level ``BuildCache``s and the objects
    holding one (the neighbour index cache), found in the loaded modules, so a cache added or
    moved later is cleared too."""
    import sys

    caching = sys.modules.get("mocapfill_gui.engine.caching")
    if caching is None:
        return []
    build_cache = caching.BuildCache
    found = []
    for name, mod in list(sys.modules.items()):
        if not name.startswith("mocapfill_gui.") or mod is None:
            continue
        for value in list(vars(mod).values()):
            if isinstance(value, build_cache):
                found.append(value)
            elif isinstance(getattr(value, "_cache", None), build_cache) and not isinstance(value, type):
                found.append(value._cache)
    return found


@pytest.fixture(autouse=True)
def _cold_engine_caches():
    """Each test starts with the engine's caches empty (neighbour indexes, priors read from
    paths, root frames, rigidity tables), as a fresh process would: whether a test takes the
    cold path never depends on which tests ran before it in the same process."""
    for cache in _engine_caches():
        cache.clear()
    yield


# --- nothing written into ../shared -----------------------------------------------------------


def shared_listing() -> dict[str, tuple[int, int]]:
    """Every path under ../shared with its size and modification time."""
    out: dict[str, tuple[int, int]] = {}
    if not SHARED.is_dir():
        return out
    for root, dirs, files in os.walk(SHARED):
        for n in dirs + files:
            p = os.path.join(root, n)
            try:
                st = os.lstat(p)
            except OSError:
                continue
            out[os.path.relpath(p, SHARED)] = (st.st_size if n in files else 0, st.st_mtime_ns)
    return out


def shared_changes(before: dict, after: dict) -> list[str]:
    added = [f"+ {p}" for p in sorted(after.keys() - before.keys())]
    removed = [f"- {p}" for p in sorted(before.keys() - after.keys())]
    changed = [f"~ {p}" for p in sorted(before.keys() & after.keys()) if before[p] != after[p]]
    return added + removed + changed


@pytest.fixture(autouse=True)
def _shared_untouched():
    """A test that writes into ../shared (a review folder beside a shared take, an export, a
    temporary) fails, named; tests copy a take to tmp_path before they open, fill or review it."""
    before = shared_listing()
    yield
    changes = shared_changes(before, shared_listing())
    if changes:
        hint = (
            " (or a test running beside it in another pytest-xdist worker)"
            if "PYTEST_XDIST_WORKER" in os.environ
            else ""
        )
        pytest.fail(f"this test{hint} wrote into {SHARED}:\n" + "\n".join(changes[:20]), pytrace=False)


def pytest_sessionstart(session):
    if not hasattr(session.config, "workerinput"):  # the main process (xdist's controller, or the only one)
        session.config._shared_before = shared_listing()


def pytest_sessionfinish(session, exitstatus):
    before = getattr(session.config, "_shared_before", None)
    if before is None:
        return
    changes = shared_changes(before, shared_listing())
    if changes:
        print(f"\nthe test run wrote into {SHARED}:\n" + "\n".join(changes[:50]))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


# --- the GUI ------------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def qapp_cls():
    """pytest-qt's QApplication, made after ``mocapfill_gui.gui`` is imported, as the application
    does: that import shares the OpenGL contexts (pyqtgraph keeps its shader programs across
    contexts), so the 3-D view of every window a test process opens draws, not only the first's."""
    from PySide6 import QtWidgets

    import mocapfill_gui.gui  # noqa: F401

    return QtWidgets.QApplication


@pytest.fixture
def gui_env(tmp_path, monkeypatch):
    """Settings, user data and cache in tmp; message boxes recorded instead of shown."""
    from mocapfill_gui.gui import dialogs

    for var, sub in (
        ("MOCAPFILL_CONFIG_DIR", "config"),
        ("MOCAPFILL_DATA_DIR", "userdata"),
        ("MOCAPFILL_CACHE_DIR", "cache"),
    ):
        monkeypatch.setenv(var, str(tmp_path / sub))
    env = SimpleNamespace(messages=[], questions=[], answer=True, tmp=tmp_path)
    monkeypatch.setattr(
        dialogs, "message", lambda parent, level, title, text: env.messages.append((level, title, text))
    )

    def ask(parent, title, text, default=False):
        env.questions.append((title, text))
        return env.answer

    monkeypatch.setattr(dialogs, "ask", ask)
    return env


@pytest.fixture
def make_window(qtbot, gui_env):
    """``make_window(size=(1500, 920))``: the real main window, shown and active; every fill it
    started is cancelled and waited for at the end."""
    from PySide6 import QtCore

    from mocapfill_gui.gui.window.main_window import MainWindow

    made = []

    def make(size=(1500, 920)):
        w = MainWindow()
        qtbot.addWidget(w)
        if size:
            w.resize(*size)
        w.show()
        qtbot.waitExposed(w)
        w.activateWindow()
        qtbot.waitUntil(w.isActiveWindow, timeout=10000)  # shortcuts need the active window
        made.append(w)
        return w

    yield make
    for w in made:
        w.fills.cancel_all()
    QtCore.QThreadPool.globalInstance().waitForDone(60000)


GUI_CUTS = [("LELB", 600, 720), ("RKNE", 1000, 1030), ("LWRA", 1500, 1560), ("LFHD", 2000, 2012), ("STRN", 300, 340)]


@pytest.fixture
def cut_take(shared_take, tmp_path):
    """01_01 with five gaps cut (GUI_CUTS), written under tmp_path/takes: the window may review it."""
    from helpers import write_with_gaps

    real = shared_take("01_01.c3d")
    folder = tmp_path / "takes"
    folder.mkdir()
    cuts = [(real.canonical.index(lab), a, b) for lab, a, b in GUI_CUTS]
    return write_with_gaps(real, cuts, folder / "01_01_cut.c3d")
