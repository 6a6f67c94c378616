"""Opening a file that a user or a folder supplies: regular files only, read up to a cap.

A named pipe (FIFO) blocks an open for reading until some writer appears, a device such as
``/dev/zero`` never ends, and a folder, a dangling symbolic link or a link loop is no file at
all. Given as a take, a label map or a manifest, or found in a folder, any of them must cost a
message, never a hang or unbounded memory. Descriptors are opened non-blocking and checked with
``fstat`` (the file checked is the file opened), then switched back to blocking for reading.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path


class NotRegularFile(OSError):
    """The path is not a regular file (or is larger than its cap); ``problem`` says what it is."""

    def __init__(self, problem: str):
        super().__init__(problem)
        self.problem = problem

    def __str__(self) -> str:
        return self.problem


def kind_of(mode: int) -> str:
    """What a file of ``mode`` is, in words ("a folder", "a named pipe (FIFO)", ...)."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    return "not a regular file"


def entry_problem(path: str | Path) -> str | None:
    """Why ``path`` is not a regular file that can be read, in words; None when it is one.

    Never opens the path, so it cannot block (a FIFO is only looked at)."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "is a symbolic link that loops back on itself"
        try:
            link = os.lstat(p)
        except OSError:
            return "no such file"
        if stat.S_ISLNK(link.st_mode):
            target = os.readlink(p)
            return f"is a symbolic link to {target}, which does not exist (an offline or unmounted drive?)"
        return f"cannot be read ({e.strerror or e})"
    if not stat.S_ISREG(st.st_mode):
        return f"is {kind_of(st.st_mode)}, not a regular file"
    if not os.access(p, os.R_OK):
        return "permission denied: the file cannot be read"
    return None


def open_regular(path: str | Path, flags: int = os.O_RDONLY, *, follow: bool = True, mode: int = 0o666) -> int:
    """A descriptor on ``path`` if it is a regular file, else ``NotRegularFile``.

    ``follow=False`` refuses a symbolic link itself (``O_NOFOLLOW``): a lock file that is a link
    must not lock, or truncate, whatever it points to. Never blocks on a FIFO."""
    extra = getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0) | getattr(os, "O_CLOEXEC", 0)
    if not follow:
        extra |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags | extra, mode)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise NotRegularFile(
                "is a symbolic link" + ("" if not follow else " that loops back on itself") + ", not a regular file"
            ) from None
        if e.errno == errno.EISDIR:
            raise NotRegularFile("is a folder, not a regular file") from None
        if e.errno == errno.ENXIO:  # a FIFO opened for writing with no reader
            raise NotRegularFile("is a named pipe (FIFO), not a regular file") from None
        raise
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise NotRegularFile(f"is {kind_of(st.st_mode)}, not a regular file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return fd


def read_regular(path: str | Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; ``NotRegularFile`` otherwise
    (at most ``limit`` + 1 bytes are read, so a file growing meanwhile cannot run memory away)."""
    fd = open_regular(path)
    with os.fdopen(fd, "rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise NotRegularFile(f"is larger than {_size(limit)}")
    return data


def _size(n: int) -> str:
    return f"{n / 2**20:g} MB" if n >= 2**20 else f"{n / 2**10:g} kB"
