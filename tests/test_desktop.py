"""Desktop integration: the wheel carries icon, desktop entry and the C3D MIME type; the MIME
type recognises real C3D files; ``--install-desktop`` writes an entry whose Exec= (``%f``)
opens a double-clicked take in mocapfill."""

from __future__ import annotations

import configparser
import os
import shlex
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from conftest import TAKES, VENDORS
from mocapfill_gui import desktop

REPO = Path(__file__).resolve().parents[1]
NS = {"m": "http://www.freedesktop.org/standards/shared-mime-info"}


def _entry(text: str) -> dict[str, str]:
    cp = configparser.ConfigParser(interpolation=None)
    cp.optionxform = str  # keys are case-sensitive
    cp.read_string(text)
    return dict(cp["Desktop Entry"])


def test_desktop_entry_opens_c3d_files():
    e = _entry(desktop.resource(desktop.DESKTOP).read_text())
    assert e["Type"] == "Application" and e["Icon"] == "mocapfill" and e["Terminal"] == "false"
    assert e["Exec"].split()[-1] == "%f"  # a file manager passes the double-clicked file
    assert desktop.MIME_TYPE in e["MimeType"].split(";")
    ET.parse(desktop.resource(desktop.ICON))  # the icon is well-formed SVG


def _magic_matches(rule: ET.Element, head: bytes) -> bool:
    assert rule.get("type") == "big16"
    off, value = int(rule.get("offset")), int(rule.get("value"), 16)
    return int.from_bytes(head[off : off + 2], "big") == value


def test_mime_type_recognises_every_real_c3d_file_and_not_others(tmp_path):
    root = ET.parse(desktop.resource(desktop.MIME)).getroot()
    (t,) = root.findall("m:mime-type", NS)
    assert t.get("type") == desktop.MIME_TYPE
    assert [g.get("pattern") for g in t.findall("m:glob", NS)] == ["*.c3d"]
    (rule,) = t.findall("m:magic/m:match", NS)
    files = sorted(TAKES.glob("*.c3d")) + sorted(VENDORS.glob("*.c3d"))
    if not files:
        pytest.skip("real data not found")
    for f in files:
        assert _magic_matches(rule, f.read_bytes()[:16]), f
    for other in (b"frame,x,y,z\n", b"\x89PNG\r\n\x1a\n", b"<?xml version"):
        assert not _magic_matches(rule, other)


def test_install_writes_entry_icon_and_mime_type(tmp_path):
    cmd = ["/opt/mocap tools/mocapfill-gui"]
    written = desktop.install(tmp_path, cmd)
    assert {p.name for p in written} == {desktop.DESKTOP, desktop.ICON, desktop.MIME}
    e = _entry((tmp_path / "applications" / desktop.DESKTOP).read_text())
    assert shlex.split(e["Exec"]) == [*cmd, "%f"] and e["TryExec"] == cmd[0]
    if shutil.which("update-mime-database"):
        globs = (tmp_path / "mime" / "globs2").read_text()
        assert f"{desktop.MIME_TYPE}:*.c3d" in globs


@pytest.mark.gui
@pytest.mark.slow
def test_the_installed_entry_opens_a_double_clicked_take(take_path, tmp_path):
    """What a file manager does with Exec=...%f: the take's path as the one argument."""
    gui = Path(sys.executable).with_name("mocapfill-gui")
    cmd = [str(gui)] if gui.exists() else [sys.executable, "-m", "mocapfill_gui"]
    desktop.install(tmp_path / "share", cmd)
    e = _entry((tmp_path / "share" / "applications" / desktop.DESKTOP).read_text())
    take = tmp_path / "my takes" / "walk 01.c3d"
    take.parent.mkdir()
    take.write_bytes(take_path("01_01.c3d").read_bytes())
    argv = [str(take) if a == "%f" else a for a in shlex.split(e["Exec"])]
    env = dict(os.environ, MOCAPFILL_SMOKE_EXIT_MS="1500", MOCAPFILL_FAIL_ON_DIALOG="1")
    for var in ("MOCAPFILL_CONFIG_DIR", "MOCAPFILL_DATA_DIR", "MOCAPFILL_CACHE_DIR"):
        env[var] = str(tmp_path / var.lower())
    p = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=180)
    assert p.returncode == 0, p.stdout + p.stderr[-2000:]
    assert "window: walk 01 - mocapfill" in p.stdout and "gaps: 0" not in p.stdout, p.stdout


@pytest.mark.slow
def test_the_wheel_carries_icon_desktop_entry_and_mime_type(tmp_path):
    cmd = [sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q", "-w", str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    (wheel,) = tmp_path.glob("mocapfill-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in (desktop.ICON, desktop.DESKTOP, desktop.MIME):
        assert f"mocapfill_gui/resources/{name}" in names, sorted(names)[:20]


def test_pyproject_names_every_package():
    """The package list is explicit (resources/ is mapped into the wheel): a new package must be in it."""
    import tomllib

    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "mocapfill_gui").rglob("__init__.py")}
    assert found | {"mocapfill_gui.resources"} == listed
