"""Hostile set-ups of the second fault campaign, shared by its tests: odd labels, damaged prior
databases, special files where a take or a map is expected, and the CLI run in-process.

Each builder makes its case under a folder the test owns; nothing here touches ../shared.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

CLI = [sys.executable, "-m", "mocapfill_gui.cli.main"]


def run_cli(*args) -> tuple[int, str, str]:
    """``mocapfill ARGS`` in this process: (exit status, stdout, stderr). An exception that escapes
    ``main`` (a traceback for the user) fails the calling test as it is."""
    from mocapfill_gui.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def run_cli_process(*args, timeout: float = 120, memory_bytes: int | None = None) -> subprocess.CompletedProcess:
    """``mocapfill ARGS`` as its own process, for cases that could hang or grow without bound
    before their fix (``TimeoutExpired`` then fails the test instead of hanging the suite)."""

    def limit() -> None:
        if memory_bytes is not None:
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))

    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          preexec_fn=limit if memory_bytes else None)  # fmt: skip


def no_traceback(*streams: str) -> bool:
    return not any("Traceback" in s for s in streams)


def copy_take(src: Path, folder: Path, name: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    dst = folder / (name or src.name)
    shutil.copyfile(src, dst)
    return dst


def relabel(src: Path, dst: Path, renames: dict[str, bytes]) -> Path:
    """A copy of ``src`` with marker labels replaced byte for byte in its parameter section (each
    new label as long as the old, so the file's layout is unchanged)."""
    data = bytearray(src.read_bytes())
    start = (data[0] - 1) * 512
    end = start + data[start + 2] * 512
    for old, new in renames.items():
        raw = old.encode("latin-1")
        assert len(new) == len(raw), (old, new)
        at = data.find(raw, start, end)
        assert at >= 0 and data.find(raw, at + 1, end) < 0, f"{old} is not a unique label of {src}"
        data[at : at + len(raw)] = new
    dst.write_bytes(bytes(data))
    return dst


def fifo(path: Path) -> Path:
    """``path`` replaced by a named pipe nobody writes to."""
    if path.exists() or path.is_symlink():
        path.unlink()
    os.mkfifo(path)
    return path


def deep_json(depth: int) -> str:
    return "[" * depth + "]" * depth
