"""Shared fixtures: the real takes in ../shared/data, skipped with a reason when absent."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
TAKES = DATA / "takes"
VENDORS = DATA / "vendors"
ARTIFACTS = REPO / "tests" / "artifacts"

TAKE_FILES = ["01_01.c3d", "85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
# logs of the programs under test go beside the other test artifacts, never into the user's folder
os.environ.setdefault("MOCAPFILL_LOG_DIR", str(ARTIFACTS / "logs"))
VENDOR_FILES = sorted(p.name for p in VENDORS.glob("*.c3d")) if VENDORS.is_dir() else []


def data_file(folder: Path, name: str) -> Path:
    p = folder / name
    if not p.is_file():
        pytest.skip(f"real data not found: {p} (see ../shared/data/README.md)")
    return p


@pytest.fixture
def take_path():
    return lambda name: data_file(TAKES, name)


@pytest.fixture
def vendor_path():
    return lambda name: data_file(VENDORS, name)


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
