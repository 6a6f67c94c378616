"""A prior database on disk: a folder with ``manifest.json`` and one sub-folder of arrays per take.

A database is shared (a lab's drive) and lives for years, so it must never be trusted blindly:
- opening checks the manifest's structure and, for every chunk, each array's shape, dtype,
  size and a checksum of a fixed sample of its blocks (a few kB per array, so a million-frame
  database still opens in a fraction of a second): a damaged or swapped chunk is refused with
  the reason, never filled from; ``verify_database`` checks the full checksums;
- writers are serialised by an OS lock on ``.lock`` (released if the holder dies); a chunk is
  written under a temporary folder name and renamed, and the manifest is replaced atomically
  last, so a killed ``add`` leaves at most a temporary folder, which the next writer removes;
- a new database is built in a temporary folder beside its target and renamed into place, so
  a failed build (a full disk) leaves nothing.
Format 1 manifests (no checksums) are still read; the next ``add`` records their checksums.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from mocapfill_gui.core.errors import describe_os_error
from mocapfill_gui.core.file_lock import LockTimeout, exclusive
from mocapfill_gui.core.files import atomic_output, writer_gone, writer_tag
from mocapfill_gui.core.regular_files import NotRegularFile, entry_problem, open_regular, read_regular
from mocapfill_gui.core.take import file_sha256
from mocapfill_gui.engine.api import UNIT_SCALE
from mocapfill_gui.engine.prior.database import (
    Chunk,
    Mapper,
    PriorDatabase,
    PriorError,
    Report,
    add_sources,
    expand_sources,
)

log = logging.getLogger(__name__)
FORMAT = "mocapfill-prior/2"
READABLE = ("mocapfill-prior/1", FORMAT)
ARRAYS = ("pose", "vel", "acc", "present")
SAMPLE_BLOCKS = 16
SAMPLE_BYTES = 4096
FOLDER_NAME = re.compile(r"^[0-9]{5}$")
TMP_PREFIX = ".tmp-"
LOCK_TIMEOUT_S = 600.0
MANIFEST_BYTES = 256 * 2**20  # a million chunks' worth of entries; anything larger is not a manifest


# -- checksums -----------------------------------------------------------------------------------


class _Hashing:
    """A write-only file wrapper that hashes what passes through (np.save writes into it)."""

    def __init__(self, f: BinaryIO):
        self.f, self.h, self.n = f, hashlib.sha256(), 0

    def write(self, b: Any) -> int:
        mv = memoryview(b).cast("B")
        self.h.update(mv)
        self.n += len(mv)
        return self.f.write(mv)


def sample_digest(path: Path) -> str:
    """sha256 of the file's size and of SAMPLE_BLOCKS blocks spread evenly over it."""
    size = path.stat().st_size
    h = hashlib.sha256(str(size).encode())
    with os.fdopen(open_regular(path), "rb") as f:
        last = max(0, size - SAMPLE_BYTES)
        for off in sorted({int(round(i * last / max(SAMPLE_BLOCKS - 1, 1))) for i in range(SAMPLE_BLOCKS)}):
            f.seek(off)
            h.update(f.read(SAMPLE_BYTES))
    return h.hexdigest()


# -- manifest ------------------------------------------------------------------------------------


def _require(cond: bool, path: Path, problem: str) -> None:
    if not cond:
        raise PriorError(path, f"manifest.json is damaged: {problem}")


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_manifest(path: Path, meta: object) -> dict:
    """The manifest's structure, field by field; a PriorError saying what is wrong."""
    _require(isinstance(meta, dict), path, f"it holds a JSON {type(meta).__name__}, not a database description")
    assert isinstance(meta, dict)
    fmt = meta.get("format")
    if fmt not in READABLE:
        raise PriorError(path, f"unknown database format {fmt!r} (this mocapfill reads {', '.join(READABLE)})")
    labels: Any = meta.get("labels")
    _require(isinstance(labels, list) and bool(labels) and all(isinstance(s, str) for s in labels), path,
             "'labels' must be a list of marker names")  # fmt: skip
    _require(len(set(labels)) == len(labels), path, "'labels' names a marker twice")
    cluster: Any = meta.get("cluster")
    _require(isinstance(cluster, list) and len(cluster) >= 3 and all(c in labels for c in cluster), path,
             "'cluster' must name at least three of the database's markers")  # fmt: skip
    _require(meta.get("units", "mm") in UNIT_SCALE, path, f"'units' must be one of {', '.join(UNIT_SCALE)}")
    _require(isinstance(meta.get("uid", ""), str), path, "'uid' must be text")
    skipped: Any = meta.get("skipped", [])
    _require(isinstance(skipped, list) and all(isinstance(s, str) for s in skipped), path,
             "'skipped' must be a list of texts")  # fmt: skip
    chunks: Any = meta.get("chunks")
    _require(isinstance(chunks, list), path, "'chunks' must be a list")
    folders = set()
    for i, c in enumerate(chunks):
        where = f"chunk {i + 1}"
        _require(isinstance(c, dict), path, f"{where} is not an object")
        for key in ("name", "source", "sha256", "folder"):
            _require(isinstance(c.get(key), str), path, f"{where} has no text '{key}'")
        _require(bool(FOLDER_NAME.match(c["folder"])), path, f"{where} names the folder {c['folder']!r}")
        _require(c["folder"] not in folders, path, f"two chunks share the folder {c['folder']}")
        folders.add(c["folder"])
        _require(_is_number(c.get("rate")) and c["rate"] > 0, path, f"{where} has no positive frame 'rate'")
        _require(isinstance(c.get("frames"), int) and not isinstance(c["frames"], bool) and c["frames"] >= 0, path,
                 f"{where} has no whole number of 'frames'")  # fmt: skip
        _require(_is_number(c.get("scale", 0.0)) and c.get("scale", 0.0) >= 0, path, f"{where} has a bad 'scale'")
        arrays = c.get("arrays")
        if fmt == FORMAT:
            _require(isinstance(arrays, dict) and all(isinstance(arrays.get(w), dict) for w in ARRAYS), path,
                     f"{where} has no checksums for its arrays")  # fmt: skip
    return meta


def _expected(c: dict, n_labels: int) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    n = c["frames"]
    return {
        "pose": ((n, n_labels, 3), np.dtype(np.float32)),
        "vel": ((n, n_labels, 3), np.dtype(np.float32)),
        "acc": ((n, n_labels, 3), np.dtype(np.float32)),
        "present": ((n, n_labels), np.dtype(bool)),
    }


def _open_chunk(path: Path, c: dict, n_labels: int) -> dict[str, np.ndarray]:
    """The chunk's arrays, memory-mapped, each checked against the manifest."""
    folder = path / "chunks" / c["folder"]
    where = f"chunk {c['folder']} ({c['name']})"
    out = {}
    for w, (shape, dtype) in _expected(c, n_labels).items():
        f = folder / f"{w}.npy"
        problem = entry_problem(f)  # a named pipe here would block the read below for ever
        if problem == "no such file":
            raise PriorError(f, f"{where}: the array file is missing")
        if problem is not None:
            raise PriorError(f, f"{where}: the array file {problem}")
        if f.stat().st_size == 0:
            raise PriorError(f, f"{where}: the array file is empty (0 bytes)")
        try:
            arr = np.load(f, mmap_mode="r", allow_pickle=False)
        except FileNotFoundError:
            raise PriorError(f, f"{where}: the array file is missing") from None
        except (OSError, ValueError, EOFError) as e:
            raise PriorError(f, f"{where}: the array file is damaged ({e})") from None
        if arr.shape != shape or arr.dtype != dtype:
            raise PriorError(f, f"{where}: holds a {arr.dtype} array of shape {arr.shape}, the manifest expects "
                                f"{dtype} {shape} — a chunk of another take or database?")  # fmt: skip
        meta = (c.get("arrays") or {}).get(w)
        if meta is not None:
            if f.stat().st_size != meta.get("bytes") or sample_digest(f) != meta.get("sample"):
                raise PriorError(f, f"{where}: the array does not match its checksum — damaged, or swapped in "
                                    "from another chunk")  # fmt: skip
        out[w] = arr
    return out


def load_database(path: str | Path) -> PriorDatabase:
    """Open a saved database (arrays memory-mapped), checked against its manifest."""
    path = Path(path).expanduser().absolute()
    man = path / "manifest.json"
    problem = entry_problem(man)
    if problem == "no such file":
        raise PriorError(path, "not a prior database (no manifest.json)")
    if problem is not None:
        raise PriorError(man, f"manifest.json {problem}")
    try:
        meta = json.loads(read_regular(man, MANIFEST_BYTES).decode("utf-8"))
    except RecursionError:
        raise PriorError(path, "manifest.json is damaged: it is nested too deeply to be a manifest") from None
    except NotRegularFile as e:
        raise PriorError(man, f"manifest.json {e}") from None
    except (OSError, ValueError) as e:
        raise PriorError(path, f"manifest.json is unreadable: {e}") from None
    meta = _check_manifest(path, meta)
    db = PriorDatabase(list(meta["labels"]), tuple(meta["cluster"]), meta.get("units", "mm"), path=path,
                       skipped=list(meta.get("skipped", [])), uid=meta.get("uid") or hashlib.sha256(
                           str(path).encode()).hexdigest()[:32])  # fmt: skip
    for c in meta["chunks"]:
        arrays = _open_chunk(path, c, len(db.labels))
        db.chunks.append(Chunk(c["name"], c["source"], c["sha256"], float(c["rate"]), folder=c["folder"],
                               scale=float(c.get("scale", 0.0)), stored=c.get("arrays"), **arrays))  # fmt: skip
    return db


def verify_database(path: str | Path) -> list[str]:
    """Full check: every array against its recorded sha256. Returns the problems (empty: all well)."""
    db = load_database(path)
    problems = []
    for c in db.chunks:
        stored = c.stored
        if not stored:
            problems.append(f"chunk {c.folder} ({c.name}): no checksums recorded (format 1); 'prior add' records them")
            continue
        for w in ARRAYS:
            f = db.path / "chunks" / c.folder / f"{w}.npy"  # type: ignore[operator]
            if file_sha256(f) != stored[w]["sha256"]:
                problems.append(f"{f}: does not match its sha256 — damaged")
    return problems


def _manifest(db: PriorDatabase) -> dict:
    return {
        "format": FORMAT,
        "labels": db.labels,
        "cluster": list(db.cluster),
        "units": db.units,
        "uid": db.uid,
        "chunks": [
            {
                "name": c.name,
                "source": c.source,
                "sha256": c.sha256,
                "rate": c.rate,
                "frames": c.n_frames,
                "folder": c.folder,
                "scale": c.scale,
                "arrays": c.stored,
            }
            for c in db.chunks
        ],
        "skipped": db.skipped,
    }


def write_manifest(db: PriorDatabase, path: Path | None = None) -> None:
    """Replace the manifest atomically (the commit point of every change)."""
    target = (path or db.path) / "manifest.json"  # type: ignore[operator]
    text = json.dumps(_manifest(db), indent=1).encode("utf-8")
    with atomic_output(target, overwrite=True) as f:
        f.write(text)


# -- writing chunks ------------------------------------------------------------------------------


def _stored(folder: Path, w: str, n: int, digest: str) -> dict:
    f = folder / f"{w}.npy"
    return {"bytes": n, "sha256": digest, "sample": sample_digest(f)}


def _write_arrays(folder: Path, chunk: Chunk) -> dict:
    folder.mkdir(parents=True)
    meta = {}
    for w in ARRAYS:
        with open(folder / f"{w}.npy", "wb") as f:
            h = _Hashing(f)
            np.save(h, np.ascontiguousarray(getattr(chunk, w)), allow_pickle=False)
            f.flush()
            os.fsync(f.fileno())
        meta[w] = _stored(folder, w, h.n, h.h.hexdigest())
    return meta


def _free_folder(chunks_dir: Path, used: set[str]) -> str:
    n = len(used)
    while f"{n:05d}" in used or (chunks_dir / f"{n:05d}").exists():
        n += 1
    return f"{n:05d}"


def _sweep(chunks_dir: Path, referenced: set[str]) -> None:
    """Leftovers of writers that died (only ever called with the lock held): temporary chunk
    folders of dead processes, and chunk folders the manifest does not name (renamed into place
    by a write killed before its manifest, or by older versions' interrupted adds)."""
    if not chunks_dir.is_dir():
        return
    for p in chunks_dir.iterdir():
        if p.name.startswith(TMP_PREFIX):
            tag = p.name[len(TMP_PREFIX) :].rsplit("-", 1)[0]
            if not writer_gone(tag):  # a live writer's, or another host's: left alone
                continue
        elif not (FOLDER_NAME.match(p.name) and p.name not in referenced):
            continue
        shutil.rmtree(p, ignore_errors=True)
        log.info("prior: removed %s, left by an interrupted write", p)


def _store_chunk(root: Path, chunk: Chunk, used: set[str]) -> None:
    """Write one chunk's arrays under a temporary name, then rename it into ``chunks/``."""
    chunks_dir = root / "chunks"
    chunks_dir.mkdir(parents=True, exist_ok=True)
    tmp = chunks_dir / f"{TMP_PREFIX}{writer_tag()}-{secrets.token_hex(4)}"
    try:
        stored = _write_arrays(tmp, chunk)
        name = _free_folder(chunks_dir, used)
        os.rename(tmp, chunks_dir / name)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    used.add(name)
    chunk.folder = name
    chunk.stored = stored
    for w in ARRAYS:  # from now on read from disk, like a loaded database
        setattr(chunk, w, np.load(chunks_dir / name / f"{w}.npy", mmap_mode="r"))


def _upgrade(db: PriorDatabase) -> None:
    """Record the checksums of chunks written by format 1."""
    for c in db.chunks:
        if not c.stored:
            folder = db.path / "chunks" / c.folder  # type: ignore[operator]
            c.stored = {w: _stored(folder, w, (folder / f"{w}.npy").stat().st_size, file_sha256(folder / f"{w}.npy"))
                        for w in ARRAYS}  # fmt: skip


# -- public operations ---------------------------------------------------------------------------


def _os_failure(path: Path, e: OSError) -> PriorError:
    return PriorError(path, f"could not write the database: {describe_os_error(e)}")


def check_new_database(path: str | Path) -> Path:
    """The absolute path, if a new database may be created there; else a PriorError saying why."""
    path = Path(path).expanduser().absolute()
    if (path / "manifest.json").exists():
        raise PriorError(path, "is already a prior database; grow it with 'mocapfill prior add' or choose a new name")
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise PriorError(path, "exists and is not a prior database; choose a new name")
    if not path.parent.is_dir():
        raise PriorError(path, f"folder {path.parent} does not exist")
    return path


def save_database(db: PriorDatabase, path: str | Path) -> PriorDatabase:
    """Write a new database at ``path`` (which must not be a database already).

    Built in a temporary folder beside the target and renamed into place: a failure at any
    step leaves no database, and no half of one.
    """
    path = check_new_database(path)
    tmp = path.parent / f".{path.name[:64]}{TMP_PREFIX}{writer_tag()}-{secrets.token_hex(4)}"
    try:
        tmp.mkdir()
        used: set[str] = set()
        for c in db.chunks:
            _store_chunk(tmp, c, used)
        write_manifest(db, tmp)
        if path.exists():
            path.rmdir()  # the empty folder the user chose
        os.rename(tmp, path)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _os_failure(path, e) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    for c in db.chunks:  # memory maps point into the temporary folder's old name: reopen
        for w in ARRAYS:
            setattr(c, w, np.load(path / "chunks" / c.folder / f"{w}.npy", mmap_mode="r"))
    db.path = path
    return db


def create_database(path: str | Path, labels: list[str], cluster: tuple[str, ...], units: str = "mm") -> PriorDatabase:
    """An empty database, to be filled chunk by chunk with ``append_chunk`` (bounded memory)."""
    return save_database(PriorDatabase(list(labels), tuple(cluster), units), path)


def append_chunk(db: PriorDatabase, chunk: Chunk, write: bool = True) -> None:
    """Store one normalised chunk in a saved database; ``write=False`` defers the manifest
    (call ``write_manifest(db)`` once at the end)."""
    if db.path is None:
        raise PriorError("(database)", "append_chunk needs a saved database")
    try:
        _store_chunk(db.path, chunk, {c.folder for c in db.chunks})
        db.chunks.append(chunk)
        if write:
            write_manifest(db)
    except OSError as e:
        raise _os_failure(db.path, e) from None


def add_to_database(
    path: str | Path,
    sources: Iterable[str | Path],
    progress: Report | None = None,
    cancel: Callable[[], bool] | None = None,
    mapper: Mapper | None = None,
) -> tuple[PriorDatabase, list[Chunk]]:
    """Append takes to a saved database; existing chunks are neither read nor rewritten.

    Sources are normalised first (in parallel with other writers); then, holding the
    database's lock, the manifest is read again, takes another writer added meanwhile are
    skipped, and the new chunks and the manifest are written.
    """
    path = Path(path).expanduser().absolute()
    reference = load_database(path)
    on_disk = len(reference.skipped)
    new = add_sources(reference, expand_sources(sources), "the database", progress, cancel, mapper)
    notes = reference.skipped[on_disk:]
    try:
        with exclusive(path / ".lock", LOCK_TIMEOUT_S):
            db = load_database(path)
            _sweep(path / "chunks", {c.folder for c in db.chunks})
            known = {c.sha256 for c in db.chunks}
            added = []
            for c in new:
                if c.sha256 in known:
                    notes.append(f"{c.source}: already in the database")
                    continue
                append_chunk(db, c, write=False)
                known.add(c.sha256)
                added.append(c)
            db.skipped += [s for s in notes if s not in db.skipped]
            if added or notes:
                _upgrade(db)
                write_manifest(db)
    except LockTimeout:
        raise PriorError(path, f"another program has been writing this database for {LOCK_TIMEOUT_S:g} s; "
                               "try again when it is done") from None  # fmt: skip
    except OSError as e:
        raise _os_failure(path, e) from None
    return db, added


__all__ = [
    "FORMAT",
    "add_to_database",
    "append_chunk",
    "check_new_database",
    "create_database",
    "load_database",
    "save_database",
    "verify_database",
    "write_manifest",
]
