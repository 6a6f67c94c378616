"""Atomic writes that honour the user's umask, with temporaries that name their writer.

Why not ``tempfile.mkstemp``: it creates files 0600 whatever the umask, so a prior database or
a review written on a lab's shared drive would be unreadable by colleagues. Here temporaries
are created with mode 0666 and the kernel applies the umask, as for any file the user makes.

Every temporary's name carries ``writer_tag()`` (host and pid), so a process cleaning up after
a killed writer can tell its own files, and a live writer's, from a dead one's.
"""

from __future__ import annotations

import os
import re
import secrets
import socket
from pathlib import Path

TMP_MARK = ".tmp"


def writer_tag(pid: int | None = None, host: str | None = None) -> str:
    host = re.sub(r"[^A-Za-z0-9]+", "", host if host is not None else socket.gethostname())[:32] or "host"
    return f"{host}~{os.getpid() if pid is None else pid}"


def tag_of(temp_name: str) -> str | None:
    """The writer tag in a temporary's name made by ``create_temp``, or None (older names)."""
    m = re.search(r"\.([A-Za-z0-9]+~\d+)\.[0-9a-f]{12}\.tmp", temp_name)
    return m.group(1) if m else None


def create_temp(target: Path, suffix: str = "") -> tuple[int, Path]:
    """Open a new temporary beside ``target`` (hidden, named after it and its writer)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        tmp = target.parent / f".{target.name}.{writer_tag()}.{secrets.token_hex(6)}{TMP_MARK}{suffix}"
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue


def atomic_write(path: Path, data: bytes, fsync: bool = True) -> None:
    """Replace ``path`` with ``data``: readers see the old file or the new one, never a part."""
    fd, tmp = create_temp(path)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
