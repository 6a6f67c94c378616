"""Writing files so readers only ever see the old one or the whole new one, with the user's umask.

Every output of mocapfill (cleaned C3D, TRC/CSV, database manifests and chunks, review files) is
written to a temporary in the target's folder, flushed, checked, then published in one step:
replacing the target only when the caller allows it, else created exclusively, so two processes
writing the same new file cannot silently replace each other's work.

Why not ``tempfile.mkstemp``: it creates files 0600 whatever the umask, so a prior database or a
review written on a lab's shared drive would be unreadable by colleagues. Here temporaries are
created with mode 0666 and the kernel applies the umask, as for any file the user makes.

Every temporary's name carries ``writer_tag()`` (host and pid), so a process cleaning up after a
killed writer can tell its own files, and a live writer's, from a dead one's; names stay short
whatever the target is called, so a target near the file-name limit still gets a temporary.
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import socket
import stat
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

import psutil

TMP_MARK = ".tmp"
NAME_KEPT = 64  # characters of the target's name kept in its temporary's name
_TAG = re.compile(r"\.([A-Za-z0-9]+~\d+)\.[0-9a-f]{12}\.tmp")


def may_write(folder: Path) -> bool:
    """Writable by its permission bits too: root passes ``os.access`` even on a folder
    marked read-only (like a shared data folder), and we respect the marking."""
    try:
        mode = folder.stat().st_mode
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK) and bool(mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9]+", "", socket.gethostname())[:32] or "host"


def writer_tag(pid: int | None = None, host: str | None = None) -> str:
    host = re.sub(r"[^A-Za-z0-9]+", "", host)[:32] if host is not None else _host()
    return f"{host or 'host'}~{os.getpid() if pid is None else pid}"


def tag_of(temp_name: str) -> str | None:
    """The writer tag in a temporary's name made by ``create_temp``, or None (older names)."""
    m = _TAG.search(temp_name)
    return m.group(1) if m else None


def create_temp(target: Path, suffix: str = "") -> tuple[int, Path]:
    """Open a new temporary beside ``target`` (hidden, named after it and its writer)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        name = f".{target.name[:NAME_KEPT]}.{writer_tag()}.{secrets.token_hex(6)}{TMP_MARK}{suffix}"
        try:
            return os.open(target.parent / name, flags, 0o666), target.parent / name
        except FileExistsError:
            continue


def writer_gone(tag: str | None) -> bool:
    """True only for a writer known to be dead: on this host, with no such process running.

    Another host's writer may still be running (a shared drive): never judged gone here.
    """
    if not tag or "~" not in tag:
        return False
    host, _, pid = tag.rpartition("~")
    if host != _host() or not pid.isdigit():
        return False
    return int(pid) != os.getpid() and not _running(int(pid))


def _running(pid: int) -> bool:
    """A zombie is dead: a writer whose parent was killed stays one wherever nothing reaps orphans
    (a container's init), and its temporaries would never be swept."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False
    except psutil.Error:  # cannot tell (access denied): keep its files
        return True


def sweep_dead_writers(folder: Path, pattern: str = f".*{TMP_MARK}*") -> list[Path]:
    """Remove temporaries in ``folder`` left by writers that died; returns what went."""
    removed: list[Path] = []
    try:
        found = list(folder.glob(pattern))
    except OSError:
        return removed
    for p in found:
        if writer_gone(tag_of(p.name)):
            try:
                p.unlink()
                removed.append(p)
            except OSError:
                pass
    return removed


def publish(tmp: Path, target: Path, overwrite: bool) -> None:
    """Move the finished temporary to ``target`` in one step.

    Without ``overwrite`` the target is created exclusively (a hard link fails if it exists);
    ``FileExistsError`` means another writer got there first. Where hard links are not
    supported, an exclusive rename is used instead (Windows' rename never replaces).
    """
    if overwrite:
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise
    except OSError as e:
        if e.errno not in (errno.EPERM, errno.EXDEV, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK, errno.EACCES):
            raise
        if target.exists():
            raise FileExistsError(errno.EEXIST, "file exists", str(target)) from None
        os.rename(tmp, target)
        return
    os.unlink(tmp)


@contextmanager
def atomic_output(
    target: Path, overwrite: bool = True, check: Callable[[Path], None] | None = None, fsync: bool = True
) -> Iterator[BinaryIO]:
    """``with atomic_output(path, overwrite) as f: f.write(...)`` — the target appears only when
    the block ends without an error and ``check(temporary)`` passes; on any error (or a kill)
    nothing partial is left under the target's name. Temporaries of dead writers in the folder
    are removed first."""
    sweep_dead_writers(target.parent)
    fd, tmp = create_temp(target)
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            if fsync:
                os.fsync(f.fileno())
        if check is not None:
            check(tmp)
        publish(tmp, target, overwrite)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write(path: Path, data: bytes, fsync: bool = True) -> None:
    """Replace ``path`` with ``data``: readers see the old file or the new one, never a part."""
    with atomic_output(path, overwrite=True, fsync=fsync) as f:
        f.write(data)
