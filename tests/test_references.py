"""Every reference a comment, docstring or document makes resolves inside the repository: no
issue number of a tracker the reader does not have, no document that is not here, no dead link."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

from conftest import REPO

CODE = ["mocapfill_gui", "tests", "benchmarks", "packaging"]
ISSUE = re.compile(r"\bissues?\s*(?:#\s*)?\d+", re.I)
MD_PATH = re.compile(r"(?<![\w/.-])((?:\.{1,2}/)?[\w./-]*\w\.md)(#[\w-]+)?")
MD_LINK = re.compile(r"\]\(([^)\s#]*)(#[^)\s]*)?\)")


NOT_OURS = {"artifacts", "build", "dist"}  # what tests and the bundle's build write (.gitignore): not the repository's


def _ours(p: Path) -> bool:
    return not NOT_OURS & set(p.relative_to(REPO).parts)


def _python_files() -> list[Path]:
    return sorted(p for d in CODE for p in (REPO / d).rglob("*.py") if _ours(p))


def _notes(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring in a Python file."""
    src = path.read_text(encoding="utf-8")
    out = [
        (tok.start[0], tok.string)
        for tok in tokenize.generate_tokens(io.StringIO(src).readline)
        if tok.type == tokenize.COMMENT
    ]
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc and node.body:
                out.append((node.body[0].lineno, doc))
    return out


def _anchors(md: Path) -> set[str]:
    """GitHub's anchors of a Markdown file's headings."""
    found = set()
    for line in md.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#+\s+(.*)", line)
        if m:
            found.add(re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-"))
    return found


def _resolves(cited: str, anchor: str | None, here: Path) -> bool:
    for base in (REPO, here.parent):
        target = (base / cited).resolve()
        if target.is_file() and REPO in target.parents:
            return anchor is None or anchor[1:] in _anchors(target)
    return False


def test_comments_cite_no_issue_numbers_and_only_documents_that_are_here():
    bad = []
    for path in _python_files():
        for line, text in _notes(path):
            where = f"{path.relative_to(REPO)}:{line}"
            bad += [f"{where}: {m.group()!r}" for m in ISSUE.finditer(text)]
            bad += [
                f"{where}: {m.group()!r} is not in the repository"
                for m in MD_PATH.finditer(text)
                if not _resolves(m.group(1), m.group(2), path)
            ]
    assert not bad, "\n".join(bad)


def _documents() -> list[Path]:
    docs = [REPO / "README.md", REPO / "CHANGELOG.md", *sorted((REPO / "docs").glob("*.md"))]
    docs += sorted(p for d in ("benchmarks", "packaging", "tests") for p in (REPO / d).rglob("*.md"))
    return [p for p in docs if p.is_file() and _ours(p)]


@pytest.mark.parametrize("doc", _documents(), ids=lambda p: str(p.relative_to(REPO)))
def test_documents_link_only_to_what_is_here(doc):
    text = doc.read_text(encoding="utf-8")
    bad = []
    for m in MD_LINK.finditer(text):
        target, anchor = m.group(1), m.group(2)
        if re.match(r"[a-z]+:", target):  # a web address
            continue
        path = (doc.parent / target).resolve() if target else doc
        if not path.exists() or REPO not in [path, *path.parents]:
            bad.append(f"{m.group()}: no such file")
        elif anchor and path.suffix == ".md" and anchor[1:] not in _anchors(path):
            bad.append(f"{m.group()}: no such section")
    bad += [f"{m.group()!r}" for m in ISSUE.finditer(text) if doc.name != "CHANGELOG.md"]
    assert not bad, "\n".join(bad)


def test_the_reference_checks_catch_what_they_are_for(tmp_path):
    """The patterns find an issue number, a missing document and a missing section."""
    assert ISSUE.search("a long take's copies add up (issue 13)") and ISSUE.search("see issues 8 and 13")
    assert not ISSUE.search("an issue with the take") and not ISSUE.search("colour #1e90ff")
    here = REPO / "mocapfill_gui" / "x.py"
    assert not _resolves("DESIGN.md", None, here)
    assert _resolves("docs/architecture.md", None, here)
    assert not _resolves("docs/architecture.md", "#no-such-section", here)
    cited = [m.group(1) for m in MD_PATH.finditer("(see docs/methods.md, README.md)")]
    assert cited == ["docs/methods.md", "README.md"]
