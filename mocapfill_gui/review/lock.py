"""One writer per review folder: an OS lock on ``review.lock``, with a note saying who holds it.

Why an OS lock and not a lock file that exists or not: the kernel (or the file server of a
shared drive: NFS and SMB forward byte-range locks) releases it when the holder dies, so a
lock left by a killed or crashed instance is taken over at once and safely (no two openers can
both win, unlike "is that pid alive? then delete the file"), and no heartbeat is needed.

The locked byte lies far past the note (Windows locks are mandatory: a locked byte cannot be
read), so a second instance can always read who holds the lock. The lock file is never
deleted, so two openers can never lock two different files of the same name.

POSIX record locks belong to the process and vanish when any descriptor of the file closes,
so within one process the lock is counted (a window that reopens its own take stays the
writer) and the file is opened once.

A ``review.lock`` that is not a regular file (a symbolic link, a folder, a named pipe) is never
followed, written or waited on: no one can be the writer until it is removed, so every opener
reads the review and says why, and the link's target is never touched.
"""

from __future__ import annotations

import getpass
import json
import logging
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from mocapfill_gui.core.file_lock import try_lock, unlock
from mocapfill_gui.core.regular_files import NotRegularFile, open_regular

log = logging.getLogger(__name__)
LOCK_NAME = "review.lock"
LOCK_OFFSET = 1 << 30
NOTE_BYTES = 4096


@dataclass(frozen=True)
class Holder:
    """Who writes a review: shown to a second instance, which opens it read-only."""

    user: str
    host: str
    pid: int
    since: str  # local time, ISO 8601
    program: str = "mocapfill"
    problem: str = ""  # no one can write: the lock file itself is not a file (then the rest is empty)

    def describe(self) -> str:
        if self.problem:
            return f"no one ({self.problem})"
        return f"{self.user} on {self.host} (process {self.pid}, since {self.since.replace('T', ' ')})"

    def short(self) -> str:
        if self.problem:
            return "no writer: review.lock is not a file"
        return f"{self.user} on {self.host}, pid {self.pid}"

    @classmethod
    def nobody(cls, path: Path, problem: str) -> Holder:
        return cls("", "", 0, "", problem=f"{path.name} in {path.parent} {problem}; remove it to write this review")

    @classmethod
    def me(cls) -> Holder:
        try:
            user = getpass.getuser()
        except (OSError, KeyError, ImportError):
            user = "unknown user"
        return cls(user, socket.gethostname(), os.getpid(), time.strftime("%Y-%m-%dT%H:%M:%S"))


UNKNOWN = Holder("another instance", "unknown host", 0, "unknown time")


class _Held:
    def __init__(self, fd: int, holder: Holder, os_locked: bool):
        self.fd, self.holder, self.os_locked, self.count = fd, holder, os_locked, 1


_HELD: dict[str, _Held] = {}
_GUARD = threading.Lock()


def _key(path: Path) -> str:
    return os.path.normcase(os.path.realpath(path))


def _try_lock(fd: int) -> bool:
    return try_lock(fd, LOCK_OFFSET, per_process=True)


def _unlock(fd: int) -> None:
    unlock(fd, LOCK_OFFSET, per_process=True)


def _write_note(fd: int, holder: Holder) -> None:
    data = json.dumps({k: v for k, v in holder.__dict__.items() if k != "problem"}).encode()
    os.lseek(fd, 0, os.SEEK_SET)
    os.write(fd, data)
    os.ftruncate(fd, len(data))
    os.fsync(fd)


def _read_holder(folder: Path) -> Holder:
    """Who holds the lock, as its note says (the note may be a moment behind a new holder)."""
    for attempt in range(5):
        try:
            with os.fdopen(open_regular(Path(folder) / LOCK_NAME, follow=False), "rb") as f:
                note = json.loads(f.read(NOTE_BYTES) or b"null")
            if isinstance(note, dict):
                return Holder(**{k: note[k] for k in ("user", "host", "pid", "since") if k in note})
        except (OSError, ValueError, TypeError):
            pass
        time.sleep(0.05 * (attempt + 1))  # the holder locks first and writes its note right after
    return UNKNOWN


class ReviewLock:
    """``held``: this process is the folder's writer; else ``holder`` says who is."""

    def __init__(self, folder: Path, held: bool, holder: Holder, note: str = ""):
        self.folder, self.held, self.holder, self.note = folder, held, holder, note
        self._released = not held

    @classmethod
    def acquire(cls, folder: str | Path) -> ReviewLock:
        folder = Path(folder)
        path = folder / LOCK_NAME
        me = Holder.me()
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:  # nothing can be saved here anyway; the autosave will say so
            return cls(folder, True, me, f"no lock: {e}")
        with _GUARD:
            key = _key(path)
            held = _HELD.get(key)
            if held is not None:
                held.count += 1
                return cls(folder, True, held.holder)
            try:
                fd = open_regular(path, os.O_RDWR | os.O_CREAT, follow=False)
            except NotRegularFile as e:
                log.warning("%s %s; the review is read-only until it is removed", path, e)
                return cls(folder, False, Holder.nobody(path, str(e)))
            except OSError as e:
                log.warning("cannot create %s (%s); the review is written without a lock", path, e)
                return cls(folder, True, me, f"no lock: {e}")
            try:
                locked = _try_lock(fd)
                os_locked = True
            except OSError as e:  # a file system without locks: one writer can no longer be ensured
                log.warning("cannot lock %s (%s); the review is written without a lock", path, e)
                locked, os_locked = True, False
            if not locked:
                os.close(fd)  # no lock of ours on this file in this process: closing releases nothing
                return cls(folder, False, _read_holder(folder))
            try:
                _write_note(fd, me)
            except OSError as e:
                log.warning("cannot write the lock note in %s: %s", path, e)
            _HELD[key] = _Held(fd, me, os_locked)
        log.info("review folder %s locked by this process", folder)
        return cls(folder, True, me)

    def release(self) -> None:
        if self._released:
            return
        self._released = True
        self.held = False  # a closed store writes nothing more
        with _GUARD:
            key = _key(self.folder / LOCK_NAME)
            held = _HELD.get(key)
            if held is None:
                return
            held.count -= 1
            if held.count > 0:
                return
            del _HELD[key]
            try:
                os.ftruncate(held.fd, 0)  # the note goes with the lock; the file stays (see above)
                if held.os_locked:
                    _unlock(held.fd)
            except OSError as e:
                log.warning("releasing %s: %s", self.folder / LOCK_NAME, e)
            finally:
                os.close(held.fd)
