"""House rules that keep the engine headless and the code base navigable."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from conftest import REPO

QT_FREE = ["core", "engine", "review", "demo"]


def test_import_linter_contract():
    exe = Path(sys.executable).with_name("lint-imports")
    p = subprocess.run([str(exe)], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stdout + p.stderr


def test_core_and_engine_import_without_qt():
    mods = [
        ".".join(f.relative_to(REPO).with_suffix("").parts)
        for pkg in QT_FREE
        for f in sorted((REPO / "mocapfill_gui" / pkg).rglob("*.py"))
        if f.stem != "__init__" and f.relative_to(REPO).as_posix() != "mocapfill_gui/core/loading/child.py"
    ]
    code = (
        "import sys, importlib\n"
        f"for m in {mods!r}: importlib.import_module(m)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('PySide6', 'pyqtgraph', 'OpenGL')]\n"
        "assert not bad, bad\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stderr


def test_no_module_over_600_lines():
    big = {
        str(f.relative_to(REPO)): n
        for f in REPO.glob("mocapfill_gui/**/*.py")
        if (n := len(f.read_text().splitlines())) > 600
    }
    assert not big, big


def test_ci_runs_the_readme_test_command():
    readme = (REPO / "README.md").read_text()
    ci = (REPO / ".ci" / "run").read_text()
    m = re.search(r"<!-- test-command -->\s*```(?:bash|sh)?\n(.+?)\n```", readme, re.S)
    assert m, "README must mark its test command with <!-- test-command -->"
    command = m.group(1).strip()
    assert command in ci.splitlines(), f"{command!r} not run by .ci/run"
