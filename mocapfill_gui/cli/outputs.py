"""The files one command writes, compared with each other and with its inputs before any is read.

Compared as the file system resolves them (``sub/..``, ``./``, symbolic links, hard links), so
two spellings of one file are one file: two outputs of one command at one path, or a report or
a text export at the input take's path, is a usage error (exit 2) before anything is read or
written. Whether each output's folder exists and may be written is ``core.export.check_output``'s.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from mocapfill_gui.cli.usage import UsageError


def resolved(path: str | Path) -> Path:
    """As the file system resolves it: ``sub/..`` and symbolic links followed (also where the
    path does not exist yet), so two spellings of one place compare equal."""
    return Path(os.path.realpath(Path(path).expanduser()))


def same_file(a: str | Path, b: str | Path) -> bool:
    if resolved(a) == resolved(b):
        return True
    try:
        return os.path.samefile(a, b)  # two hard links of one file
    except OSError:
        return False


def distinct(named: Sequence[tuple[str, str | Path | None]]) -> None:
    """A ``UsageError`` when two of ``(what, path)`` are one file; entries without a path are skipped."""
    given = [(what, path) for what, path in named if path]
    for i, (what_a, a) in enumerate(given):
        for what_b, b in given[i + 1 :]:
            if same_file(a, b):
                raise UsageError(f"{what_a} {a} and {what_b} {b} are the same file; give each output its own name")
