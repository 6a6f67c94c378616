"""House rules that keep the engine headless and the code base navigable."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

import grimp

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


def lazy_exports(init: Path) -> dict[str, str]:
    """A package face's ``EXPORTS`` table (mocapfill_gui/lazy_exports.py), read from its source."""
    tree = ast.parse(init.read_text())
    consts = {
        t.id: node.value.value
        for node in tree.body
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant)
        for t in node.targets
        if isinstance(t, ast.Name)
    }
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "EXPORTS" for t in node.targets):
            assert isinstance(node.value, ast.Dict)
            return {
                ast.literal_eval(k): consts[v.id] if isinstance(v, ast.Name) else ast.literal_eval(v)
                for k, v in zip(node.value.keys, node.value.values)
                if k is not None
            }
    return {}


def type_checking_imports(init: Path) -> dict[str, str]:
    """What a face imports under ``if TYPE_CHECKING:``, name -> module: the types mypy sees."""
    found = {}
    for node in ast.parse(init.read_text()).body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom) and imp.module, ast.dump(imp)
                found.update({a.asname or a.name: imp.module for a in imp.names})
    return found


def import_graph() -> dict[str, set[str]]:
    """Which mocapfill_gui modules each one imports: every import statement, at module level,
    inside functions and under ``TYPE_CHECKING`` alike, plus each lazy face's exports (imported
    by name at run time, so no import statement shows them)."""
    graph = grimp.build_graph("mocapfill_gui", cache_dir=None)
    ours = {m for m in graph.modules if m.split(".")[0] == "mocapfill_gui"}
    edges = {m: set(graph.find_modules_directly_imported_by(m)) & ours for m in ours}
    for init in (REPO / "mocapfill_gui").rglob("__init__.py"):
        package = ".".join(init.parent.relative_to(REPO).parts)
        edges[package] |= set(lazy_exports(init).values())
    return edges


def circles(edges: Mapping[str, set[str]]) -> list[list[str]]:
    """The import circles: every group of modules that reach each other (Tarjan's strongly
    connected components of more than one module, or a module importing itself)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                group.append(w)
                if w == v:
                    break
            if len(group) > 1 or v in edges.get(v, ()):
                found.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_circle_finder_finds_circles():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a", "d"}, "e": {"a"}}
    assert sorted(circles(edges)) == [["a", "b", "c"], ["d"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle_in_mocapfill_gui():
    edges = import_graph()
    assert "mocapfill_gui.core.loading.guard" in edges["mocapfill_gui.core.take"]  # the graph sees our imports
    found = circles(edges)
    words = ["  " + " <-> ".join(c) + ": " + "; ".join(f"{m} -> {sorted(edges[m] & set(c))}" for m in c) for c in found]
    assert not found, "import circles:\n" + "\n".join(words)


def test_every_lazy_export_resolves():
    faces = {
        ".".join(init.parent.relative_to(REPO).parts): table
        for init in (REPO / "mocapfill_gui").rglob("__init__.py")
        if (table := lazy_exports(init))
    }
    assert {"mocapfill_gui.engine", "mocapfill_gui.engine.prior", "mocapfill_gui.core.loading"} <= set(faces)
    for package, table in faces.items():
        init = REPO / Path(*package.split(".")) / "__init__.py"
        assert type_checking_imports(init) == table, f"{package}: the TYPE_CHECKING imports differ from EXPORTS"
        face = importlib.import_module(package)
        assert sorted(face.__all__) == sorted(table), package
        for name, module in table.items():
            assert getattr(face, name) is getattr(importlib.import_module(module), name), f"{package}.{name}"
        assert set(table) <= set(dir(face))


PROBE = """
import contextlib, io, sys
with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
    {}
print(*sys.modules)
"""
FILL_CODE = ("numpy", "scipy", "ezc3d", "mocapfill_gui.core.take", "mocapfill_gui.engine.api", "mocapfill_gui.review")


def _modules_after(statements: str) -> set[str]:
    """The modules a fresh interpreter holds after running ``statements`` (one line, output discarded)."""
    p = subprocess.run([sys.executable, "-c", PROBE.format(statements)], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stderr
    return set(p.stdout.split())


def test_the_cli_lists_its_commands_without_importing_them():
    for argv in (["--help"], ["--version"], ["bogus"], []):
        loaded = _modules_after(f"from mocapfill_gui.cli.main import main; main({argv!r})")
        assert "mocapfill_gui.cli.main" in loaded
        assert not {m for m in loaded if m.startswith(FILL_CODE) or m.startswith("mocapfill_gui.cli.gaps")}, argv


def test_a_command_imports_its_own_module_and_no_fill_method(take_path):
    take = str(take_path("85_02.c3d"))
    loaded = _modules_after(f"from mocapfill_gui.cli.main import main; main(['gaps', {take!r}])")
    assert "mocapfill_gui.cli.gaps_cmd" in loaded and "mocapfill_gui.cli.fill_cmd" not in loaded
    methods = ("mocapfill_gui.engine.registry", "mocapfill_gui.engine.classic", "mocapfill_gui.engine.prior")
    assert not {m for m in loaded if m.startswith((*methods, "mocapfill_gui.engine.auto.choice"))}


def test_the_engine_imports_a_method_when_it_first_runs():
    loaded = _modules_after("from mocapfill_gui.engine import METHODS, FillOptions; FillOptions(method='rigid')")
    assert "mocapfill_gui.engine.registry" in loaded
    assert not {m for m in loaded if m.startswith(("mocapfill_gui.engine.classic", "mocapfill_gui.engine.prior"))}
    assert "mocapfill_gui.engine.auto.choice" not in loaded and "scipy" not in loaded
