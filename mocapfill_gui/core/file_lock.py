"""OS locks on files, released by the OS when their holder dies (so none is ever stale).

Two flavours on POSIX: a whole-file ``flock`` per open file (it serialises threads of one process
too: ``exclusive``, for writers of a shared prior database), and a byte-range record lock per
process (the review folder's one-writer lock, which counts its holders within a process itself).
Windows has one kind (``msvcrt.locking`` on a byte).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from mocapfill_gui.core.regular_files import NotRegularFile, open_regular


class LockTimeout(TimeoutError):
    """Another process held the lock for longer than we were willing to wait."""


def try_lock(fd: int, offset: int = 0, per_process: bool = False) -> bool:
    """True if locked; False if another holder has it; OSError if this file system cannot lock."""
    if sys.platform == "win32":
        import msvcrt

        os.lseek(fd, offset, os.SEEK_SET)
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except PermissionError:  # the byte is locked by another process
            return False
        return True
    import fcntl

    try:
        if per_process:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB, 1, offset, os.SEEK_SET)
        else:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        return False
    return True


def unlock(fd: int, offset: int = 0, per_process: bool = False) -> None:
    if sys.platform == "win32":
        import msvcrt

        os.lseek(fd, offset, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
        return
    import fcntl

    if per_process:
        fcntl.lockf(fd, fcntl.LOCK_UN, 1, offset, os.SEEK_SET)
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)


@contextmanager
def exclusive(path: Path, timeout: float = 120.0) -> Iterator[None]:
    """Hold the lock on ``path`` (created if needed) for the ``with`` block; ``LockTimeout``
    after ``timeout`` seconds of waiting. A lock file that is not a regular file (a link, a pipe)
    is ``NotRegularFile``: never followed or waited on."""
    try:
        fd = open_regular(path, os.O_RDWR | os.O_CREAT, follow=False)
    except NotRegularFile as e:
        raise NotRegularFile(f"its lock file {path} {e}") from None
    try:
        deadline = time.monotonic() + timeout
        while not try_lock(fd):
            if time.monotonic() > deadline:
                raise LockTimeout(f"{path} is locked by another process")
            time.sleep(0.05)
        try:
            yield
        finally:
            unlock(fd)
    finally:
        os.close(fd)
