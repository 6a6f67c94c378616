"""Errors a technician sees: each names the file (where there is one) and the problem in plain words.

One base type, so every front end reports them the same way (CLI: ``mocapfill: error: ...`` and
exit 1; GUI: a message box) and tells them apart from bugs with ``isinstance``, never by name.
"""

from __future__ import annotations

import errno
from pathlib import Path


class MocapfillError(Exception):
    """A problem the user can act on: ``path`` (may be empty) and ``problem`` in words."""

    def __init__(self, path: str | Path | None, problem: str):
        self.path = str(path) if path else ""
        self.problem = problem
        super().__init__(f"{self.path}: {problem}" if self.path else problem)

    def __reduce__(self):
        """Pickled whole (a Dask worker's refusal travels back to the client), whatever the
        subclass's own constructor takes."""
        return (_rebuild, (type(self), self.path, self.problem, dict(self.__dict__)))


def _rebuild(cls: type[MocapfillError], path: str, problem: str, state: dict) -> MocapfillError:
    error = cls.__new__(cls)
    MocapfillError.__init__(error, path, problem)
    error.__dict__.update(state)
    return error


class TakeError(MocapfillError):
    """A file could not be read as a C3D take."""


class TruncatedTake(TakeError):
    """The file holds fewer frames than it states (a cut copy): refused unless the user accepts it."""

    def __init__(self, path: str | Path | None, problem: str, held: int):
        super().__init__(path, problem)
        self.held = held


class ExportError(MocapfillError):
    """A cleaned take (or another output) could not be written; nothing partial was left."""


_OS_WORDS = {
    errno.ENOSPC: "no space left on the disk (or no free file entries)",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EROFS: "the folder is on a read-only file system",
    errno.EACCES: "permission denied: the folder cannot be written",
    errno.EPERM: "the operation is not permitted (a read-only or immutable folder?)",
    errno.ENAMETOOLONG: "the file name is too long",
    errno.ENOENT: "the folder does not exist (any more)",
}


def describe_os_error(e: OSError) -> str:
    """An operating-system error in the technician's words."""
    return _OS_WORDS.get(e.errno or 0, e.strerror or str(e))
