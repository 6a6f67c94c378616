"""Many small takes read by one guarded child, with the guard's bounds kept per file.

Starting a child per file costs about a quarter of a second (interpreter, numpy, the parser),
so 10,000 prior takes of a second each took 45 minutes, nearly all of it start-up.
Here one child reads a batch of small files one after the other, handing each take back as
soon as it is parsed. The parent still bounds every file alone: the memory cap and the
time-out are those of the file being read (the child says which by the results it has
written), and a file that breaks a bound costs only itself — the child is ended, that file
gets the error a lone load would give, and a fresh child carries on with the rest. Large
files are read alone, exactly as ``load_take`` reads them.
"""

from __future__ import annotations

import json
import logging
import pickle
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import psutil

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.loading import guard
from mocapfill_gui.core.loading.protocol import LIST, MANY, MEMORY_EXIT, STDERR, error_name, result_name
from mocapfill_gui.core.take import check_path, load_take, refuse_truncated

log = logging.getLogger(__name__)
SMALL_FILE_BYTES = 8 * 2**20  # larger files get a child of their own
BATCH_FILES = 64  # files per child: start-up shared 64 ways, and a failed child loses little
BATCH_BYTES = 64 * 2**20


class LoadCancelled(Exception):
    """``load_takes``'s ``cancel()`` turned true; the child reading was ended."""


def _batches(paths: list[Path], sizes: list[int]) -> Iterator[list[int]]:
    batch: list[int] = []
    total = 0
    for i, size in enumerate(sizes):
        if size > SMALL_FILE_BYTES:
            if batch:
                yield batch
                batch, total = [], 0
            yield [i]
            continue
        if batch and (len(batch) >= BATCH_FILES or total + size > BATCH_BYTES):
            yield batch
            batch, total = [], 0
        batch.append(i)
        total += size
    if batch:
        yield batch


def load_takes(
    paths: Sequence[Path | str],
    timeout: float = 30.0,
    progress: Callable[[int, int, Path], None] | None = None,
    cancel: Callable[[], bool] | None = None,
    accept_truncated: bool = False,
) -> Iterator[tuple[int, object]]:
    """Yield ``(index into paths, Take or TakeError)`` for every file, in the order given.

    ``progress(done, total, path)`` after each file; ``cancel()`` is checked while a child
    reads (the child is ended at once and ``LoadCancelled`` raised). A file cut short is a
    ``TruncatedTake`` unless ``accept_truncated``, as ``load_take`` reads it."""
    files = [Path(p).expanduser().absolute() for p in paths]
    sizes: list[int] = []
    ready: dict[int, object] = {}
    for i, p in enumerate(files):
        try:
            check_path(p)
            sizes.append(p.stat().st_size)
        except (TakeError, OSError) as e:
            ready[i] = e if isinstance(e, TakeError) else TakeError(p, str(e))
            sizes.append(0)
    todo = [i for i in range(len(files)) if i not in ready]
    answered = set(ready)
    done = 0
    guard.sweep_stale_folders()

    def in_order() -> Iterator[tuple[int, object]]:
        nonlocal done
        while done < len(files) and done in ready:
            answer = ready.pop(done)
            if not isinstance(answer, TakeError):
                try:
                    answer = refuse_truncated(answer, accept_truncated)  # type: ignore[arg-type]
                except TakeError as e:
                    answer = e
            yield done, answer
            done += 1
            if progress:
                progress(done, len(files), files[done - 1])

    for batch in _batches([files[i] for i in todo], [sizes[i] for i in todo]):
        batch = [todo[j] for j in batch]
        if len(batch) == 1 and sizes[batch[0]] > SMALL_FILE_BYTES:
            try:
                ready[batch[0]] = load_take(files[batch[0]], timeout, accept_truncated=accept_truncated)
            except TakeError as e:
                ready[batch[0]] = e
            answered.add(batch[0])
            yield from in_order()
            continue
        while rest := [i for i in batch if i not in answered]:
            for i, answer in _run_batch(files, sizes, rest, timeout, cancel):
                ready[i] = answer
                answered.add(i)
                yield from in_order()
    yield from in_order()  # files refused before any child ran, at the end


def _run_batch(
    files: list[Path], sizes: list[int], batch: list[int], timeout: float, cancel: Callable[[], bool] | None
) -> Iterator[tuple[int, object]]:
    """Read ``batch`` in one child until it ends, yielding each answer as it lands; the file it
    was reading when it failed gets the failure, and the caller starts another for the rest."""
    folder = guard.new_folder()
    try:
        (folder / LIST).write_text(json.dumps([str(files[i]) for i in batch]))
        budget = guard.memory_cap(max(sizes[i] for i in batch)) - guard.BASE_BYTES + guard.ADDRESS_SPACE_EXTRA
        cmd = guard.child_command([MANY, str(folder / LIST), str(folder), str(budget)])
        flags = getattr(subprocess, "CREATE_NO_WINDOW", 0) if sys.platform == "win32" else 0
        with open(folder / STDERR, "wb") as err:
            proc = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=err,
                env=guard.child_env(),
                creationflags=flags,
            )
        try:
            yield from _watch(proc, folder, files, sizes, batch, timeout, cancel)
        finally:
            guard.end_child(proc)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _collect(folder: Path, j: int, path: Path) -> object | None:
    """The child's answer for its ``j``-th file, if it has written one (the files are then removed)."""
    res, err = folder / result_name(j), folder / error_name(j)
    if res.is_file():
        with open(res, "rb") as f:
            take = pickle.load(f)
        res.unlink()
        return take
    if err.is_file():
        try:
            report = json.loads(err.read_text())
        except (OSError, ValueError):
            report = {}
        err.unlink(missing_ok=True)
        kind = report.get("kind")
        if kind == "take":
            return TakeError(path, str(report.get("problem", "the file could not be read")))
        if kind == "memory":
            return TakeError(path, guard.too_much_memory(guard.memory_cap(path.stat().st_size), path.stat().st_size))
        return TakeError(path, f"the file could not be read ({report.get('problem')})")
    return None


def _watch(
    proc: subprocess.Popen,
    folder: Path,
    files: list[Path],
    sizes: list[int],
    batch: list[int],
    timeout: float,
    cancel: Callable[[], bool] | None,
) -> Iterator[tuple[int, object]]:
    j = 0  # the child's current file, as far as its answers tell
    deadline = time.monotonic() + timeout
    try:
        watched: psutil.Process | None = psutil.Process(proc.pid)
    except psutil.Error:
        watched = None
    while j < len(batch):
        i, path, size = batch[j], files[batch[j]], sizes[batch[j]]
        answer = _collect(folder, j, path)
        if answer is not None:
            yield i, answer
            j += 1
            deadline = time.monotonic() + timeout  # every file has the whole time-out to itself
            continue
        if cancel and cancel():
            raise LoadCancelled()
        cap = guard.memory_cap(size)
        code = proc.poll()
        used = 0
        if code is None and watched is not None:
            try:
                used = guard.process_memory(watched)
            except psutil.Error:
                watched = None
        if code is None and used <= cap and time.monotonic() <= deadline:
            time.sleep(guard.POLL_S)
            continue
        if code is None:
            proc.kill()
            proc.wait(10)
        answer = _collect(folder, j, path)  # it may have finished just before it ended
        if answer is None and code == MEMORY_EXIT and j > 0:
            return  # it stopped after a file ran out of memory (said): a fresh child reads the rest
        if answer is None:
            if code is not None:
                answer = TakeError(path, guard.failure(folder, code, cap, size))
            elif used > cap:
                answer = TakeError(path, guard.too_much_memory(cap, size))
            else:
                why = f"reading the file did not finish within {timeout:g} s; it is probably corrupt"
                answer = TakeError(path, why)
        yield i, answer
        return
