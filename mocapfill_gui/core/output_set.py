"""The outputs of one command, written together: all of them, or none.

``mocapfill fill -o CLEAN.c3d --report R.json`` and ``mocapfill export --trc --csv --c3d`` write
several files. Each is first written in full to a temporary beside its target, flushed and
checked; only when every one is ready are they put in place, new files first (created
exclusively), replacements last (an existing file is kept as a hard link until all are in). A
failure at any step, a full disk or a refused rename, removes what this command put in place
and puts back what it replaced, so a failure leaves no output of the command, and no temporary.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from mocapfill_gui.core import files
from mocapfill_gui.core.errors import ExportError, describe_os_error

log = logging.getLogger(__name__)


@dataclass
class _Staged:
    target: Path
    tmp: Path
    overwrite: bool
    existed: bool
    kept: Path | None = None  # the replaced file, linked aside until every output is in place


class Outputs:
    """``add`` each output, then ``publish`` them all; leaving the ``with`` block on an error
    discards whatever was staged."""

    def __init__(self) -> None:
        self._staged: list[_Staged] = []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.discard()

    def add(self, target: Path, data: bytes, verify: Callable[[Path], None] | None = None, *,
            overwrite: bool = True) -> None:  # fmt: skip
        """Write ``data`` to a temporary beside ``target`` and ``verify(temporary)``; nothing
        appears under ``target`` yet. A new file gets the user's umask, a replaced one keeps its
        permissions."""
        target = Path(target)
        files.sweep_dead_writers(target.parent)
        try:
            existed = target.exists()
            mode = target.stat().st_mode & 0o7777 if existed else None
            fd, tmp = files.create_temp(target)
        except OSError as e:
            raise ExportError(target, f"could not write the file: {describe_os_error(e)}") from None
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            if verify is not None:
                verify(tmp)
            if mode is not None:
                os.chmod(tmp, mode)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            raise ExportError(target, f"could not write the file: {describe_os_error(e)}") from None
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        self._staged.append(_Staged(target, tmp, overwrite, existed))

    def publish(self) -> None:
        """Put every staged output in place, or none of them (``ExportError`` naming the one that failed)."""
        order = sorted(self._staged, key=lambda s: s.existed)  # new files first: nothing lost if one fails
        placed: list[_Staged] = []
        current = order[0] if order else None
        try:
            for current in order:
                if current.existed and current.overwrite and len(order) > 1:
                    current.kept = _keep_aside(current.target)
                files.publish(current.tmp, current.target, current.overwrite)
                placed.append(current)
        except OSError as e:
            self._roll_back(placed)
            self.discard()
            assert current is not None
            rest = "; none of this command's outputs was written" if len(order) > 1 else ""
            if isinstance(e, FileExistsError):
                raise ExportError(current.target, "was created by another program while this one was writing; "
                                                  f"nothing was replaced{rest}") from None  # fmt: skip
            raise ExportError(current.target, f"could not write the file: {describe_os_error(e)}{rest}") from None
        for s in placed:
            if s.kept is not None:
                s.kept.unlink(missing_ok=True)
        self._staged = []

    def discard(self) -> None:
        for s in self._staged:
            s.tmp.unlink(missing_ok=True)
            if s.kept is not None:
                s.kept.unlink(missing_ok=True)
        self._staged = []

    @staticmethod
    def _roll_back(placed: list[_Staged]) -> None:
        for s in reversed(placed):
            try:
                if s.kept is not None:
                    os.replace(s.kept, s.target)
                    s.kept = None
                elif not s.existed:
                    s.target.unlink(missing_ok=True)
            except OSError as e:  # said in the log; the error raised names the output that failed
                log.error("could not take back %s: %s", s.target, e)


def _keep_aside(target: Path) -> Path | None:
    """A hard link to the file about to be replaced, to put it back if a later output fails
    (None where the file system has no hard links: that file is then replaced for good)."""
    fd, aside = files.create_temp(target, suffix=".kept")
    os.close(fd)
    aside.unlink()
    try:
        os.link(target, aside)
    except OSError:
        return None
    return aside
