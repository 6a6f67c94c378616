"""The prior database: root-normalised poses of earlier takes, with velocities and accelerations.

One chunk per source take, everything in millimetres, float32, NaN where a marker is missing.
This module builds databases in memory from C3D takes; prior/storage.py keeps them on disk
(memory-mapped, checked, written atomically).
"""

from __future__ import annotations

import logging
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mocapfill_gui.core.errors import MocapfillError, TakeError
from mocapfill_gui.core.markersets import describe_marker_set
from mocapfill_gui.engine.api import UNIT_SCALE, Cancelled
from mocapfill_gui.engine.prior.normalise import RootError, find_root_cluster, normalise, take_root

log = logging.getLogger(__name__)
MIN_SHARED_FRACTION = 0.6  # a prior take must carry at least this share of the database's markers
MIN_PRESENT_FRACTION = 0.4  # a marker seen in fewer of the take's active frames is not a database column


class PriorError(MocapfillError):
    """A prior database or prior take cannot be used; names the file and the problem."""


class MarkerSetMismatch(PriorError):
    """The take (or a prior take) and the database do not share enough markers.

    ``problem`` is one line for a status bar: "this database uses the CMU 41-marker set;
    this take shares 0 of its markers".
    """

    def __init__(self, path: str, problem: str, shared: int, db_labels: list[str]):
        super().__init__(path, problem)
        self.shared = shared
        self.db_labels = list(db_labels)


@dataclass
class Chunk:
    """The normalised frames of one source take."""

    name: str
    source: str
    sha256: str
    rate: float
    pose: np.ndarray  # (n, M, 3) float32, root-local mm
    vel: np.ndarray  # (n, M, 3) float32, mm/s
    acc: np.ndarray  # (n, M, 3) float32, mm/s^2
    present: np.ndarray  # (n, M) bool
    folder: str = ""  # sub-folder in the database; "" for chunks not saved
    scale: float = 0.0  # body size in mm (see body_scale); 0 = unknown
    stored: dict | None = None  # per array: bytes and checksums on disk (prior/storage.py)

    @property
    def n_frames(self) -> int:
        return int(self.pose.shape[0])


@dataclass
class PriorDatabase:
    labels: list[str]
    cluster: tuple[str, ...]
    units: str = "mm"
    chunks: list[Chunk] = field(default_factory=list)
    path: Path | None = None
    skipped: list[str] = field(default_factory=list)  # "file: reason" for sources left out
    uid: str = field(default_factory=lambda: uuid.uuid4().hex)
    base: PriorDatabase | None = field(default=None, repr=False)  # set on views made by with_chunk

    @property
    def n_frames(self) -> int:
        return int(self.offsets[-1])

    @property
    def name(self) -> str:
        return self.path.name if self.path else "in-memory"

    @property
    def offsets(self) -> np.ndarray:
        """Global row of each chunk's first frame, plus the total.

        Cached per number of chunks: chunks are only ever appended, never resized.
        """
        cached = self.__dict__.get("_offsets")
        if cached is None or cached[0] != len(self.chunks):
            sizes = [c.n_frames for c in self.chunks]
            cached = (len(self.chunks), np.concatenate(([0], np.cumsum(sizes))).astype(np.int64))
            self.__dict__["_offsets"] = cached
        return cached[1]

    @property
    def sources(self) -> list[str]:
        return [c.name for c in self.chunks]

    def key(self) -> tuple:
        """Identity for index caches: changes whenever rows are added."""
        return (self.uid, tuple((c.name, c.sha256, c.n_frames) for c in self.chunks))

    def with_chunk(self, chunk: Chunk) -> PriorDatabase:
        """A view with one more (unsaved) chunk, e.g. the take's own complete frames."""
        view = PriorDatabase(
            self.labels, self.cluster, self.units, self.chunks + [chunk], self.path, list(self.skipped)
        )
        view.uid = f"{self.uid}+{chunk.sha256}"
        view.base = self
        return view

    def locate(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Global row numbers -> (chunk index, frame within chunk)."""
        off = self.offsets
        ci = np.searchsorted(off, rows, side="right") - 1
        return ci.astype(np.int32), (rows - off[ci]).astype(np.int32)

    def gather(self, rows: np.ndarray, cols: list[int] | np.ndarray, what: str = "pose") -> np.ndarray:
        """Values (rows.shape..., len(cols), 3) float32 of the given global rows and columns."""
        flat = np.asarray(rows).ravel()
        out = np.empty((flat.size, len(cols), 3), np.float32)
        if flat.size:
            ci, fr = self.locate(flat)
            order = np.argsort(ci, kind="stable")
            cuts = np.flatnonzero(np.diff(ci[order])) + 1
            cols = np.asarray(cols)
            for sel in np.split(order, cuts):
                arr = getattr(self.chunks[ci[sel[0]]], what)
                # two np.take calls: half the time of fancy-indexing rows then columns (same values)
                out[sel] = np.take(np.take(arr, fr[sel], axis=0), cols, axis=1)
        return out.reshape(np.shape(rows) + (len(cols), 3))

    def row_scale(self, rows: np.ndarray) -> np.ndarray:
        """Body scale (mm) of the source of each row; 0 where unknown."""
        scales = np.array([c.scale for c in self.chunks], np.float32)
        return scales[self.locate(np.ravel(rows))[0]].reshape(np.shape(rows))

    def info(self) -> dict:
        return {
            "name": self.name,
            "path": str(self.path) if self.path else None,
            "frames": self.n_frames,
            "markers": len(self.labels),
            "labels": list(self.labels),
            "cluster": list(self.cluster),
            "units": self.units,
            "sources": [
                {"name": c.name, "source": c.source, "sha256": c.sha256, "frames": c.n_frames, "rate": c.rate}
                for c in self.chunks
            ],
            "skipped": list(self.skipped),
        }


def usable_labels(positions: np.ndarray, labels: list[str]) -> list[str]:
    """Labelled markers seen in enough of the frames where anything is seen (drops ``*0`` and stray extras).

    Counting only active frames keeps the markers of an actor who walks through the volume
    (a gait trial sees nothing for seconds at its start and end).
    """
    vis = np.isfinite(positions).all(axis=2)
    active = vis.any(axis=1) if len(positions) else np.zeros(0, bool)
    seen = vis[active].mean(axis=0) if active.any() else np.zeros(len(labels))
    return [lab for lab, s in zip(labels, seen) if s >= MIN_PRESENT_FRACTION and not lab.startswith("*")]


def make_chunk(
    positions: np.ndarray,
    labels: list[str],
    rate: float,
    db_labels: list[str],
    cluster: tuple[str, ...],
    *,
    units: str = "mm",
    name: str = "",
    source: str = "",
    sha256: str = "",
    keep_acc: bool = True,
) -> Chunk:
    """Normalise one take's world positions into a chunk with the database's columns.

    Frames whose root had to be interpolated (cluster hidden) carry no pose: their
    normalisation is a guess and would poison the prior. ``keep_acc`` False: the acceleration,
    which a saved database stores and no fill reads, is left out (NaN, holding no memory) for a
    chunk that is never saved, the take's own frames: a third of its size on a long take.
    """
    scale = UNIT_SCALE.get(units)
    if scale is None:
        raise PriorError(source or name, f"unknown units {units!r}; expected mm, cm or m")
    n = positions.shape[0]
    world = np.full((n, len(db_labels), 3), np.nan)
    where = {lab: i for i, lab in enumerate(labels)}
    for j, lab in enumerate(db_labels):
        if lab in where:
            world[:, j] = positions[:, where[lab]] * scale
    _, root = take_root(world, db_labels, cluster)
    local = normalise(world, root)
    del world  # float64 copies of a long take add up (2 GB budget): each goes as soon as it is used
    local[~root.measured] = np.nan
    dt = 1.0 / rate
    if n >= 3:
        vel = np.gradient(local, dt, axis=0)
        acc = np.gradient(vel, dt, axis=0).astype(np.float32) if keep_acc else _no_acc(local.shape)
    else:
        vel = np.full_like(local, np.nan)
        acc = np.full_like(local, np.nan, dtype=np.float32) if keep_acc else _no_acc(local.shape)
    present = np.isfinite(local).all(axis=2) & np.isfinite(vel).all(axis=2)
    vel32 = vel.astype(np.float32)
    del vel
    exclude = [db_labels.index(c) for c in cluster]
    scale = body_scale(local, exclude)
    return Chunk(name, source, sha256, float(rate), local.astype(np.float32), vel32, acc, present, scale=scale)


def _no_acc(shape: tuple[int, ...]) -> np.ndarray:
    """A read-only all-NaN array of ``shape`` that holds one value."""
    return np.broadcast_to(np.float32(np.nan), shape)


def body_scale(local: np.ndarray, exclude: Sequence[int] = ()) -> float:
    """A body-size measure in mm: mean distance from the root of the markers that keep it best.

    Markers whose distance to the root varies least (trunk, head) measure the body rather
    than the motion; the root cluster itself is left out (it measures marker placement).
    """
    sub = local[:: max(1, len(local) // 2000)]
    r = np.linalg.norm(sub, axis=2)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: markers never seen
        med = np.nanmedian(r, axis=0)
        rel = np.nanstd(r, axis=0) / med
    rel[list(exclude)] = np.inf
    rel[~np.isfinite(rel)] = np.inf
    stable = np.argsort(rel)[:8]
    stable = stable[np.isfinite(rel[stable])]
    return float(np.mean(med[stable])) if stable.size else 0.0


def check_shared(
    path: str, take_labels: list[str], db_labels: list[str], cluster: tuple[str, ...], against: str
) -> None:
    """``against``: what ``db_labels`` belong to ("the prior database x", "the take")."""
    shared = len(set(take_labels) & set(db_labels))
    if shared < MIN_SHARED_FRACTION * len(db_labels):
        what = "this take" if against.startswith("the prior") else "this file"
        owner = "this database" if against.startswith("the prior") else against
        raise MarkerSetMismatch(
            path,
            f"{owner} uses {describe_marker_set(db_labels)}; {what} shares {shared} of its {len(db_labels)} markers",
            shared,
            db_labels,
        )
    lost = [c for c in cluster if c not in take_labels]
    if lost:
        raise PriorError(path, f"lacks the root-cluster markers {', '.join(lost)} that {against} is normalised by")


def chunk_from_file(path: Path, db_labels: list[str], cluster: tuple[str, ...], against: str) -> Chunk:
    from mocapfill_gui.core.take import load_take

    try:
        take = load_take(path)
    except TakeError as e:
        raise PriorError(e.path, e.problem) from None
    return chunk_from_take(take, path, db_labels, cluster, against)


def chunk_from_take(take, path: Path, db_labels: list[str], cluster: tuple[str, ...], against: str) -> Chunk:
    """One read prior take (a ``core.take.Take``) normalised into a chunk with the database's columns."""
    labels = usable_labels(take.positions, take.canonical)
    try:
        check_shared(str(path), labels, db_labels, cluster, against)
    except MarkerSetMismatch as e:
        if against != "the take":
            raise
        raise MarkerSetMismatch(  # the take is the reference here: say what the prior file holds
            e.path,
            f"this prior take uses {describe_marker_set(labels)}; the take shares {e.shared} of its markers",
            e.shared,
            labels,
        ) from None
    try:
        return make_chunk(
            take.positions,
            take.canonical,
            take.rate,
            db_labels,
            cluster,
            units=take.units,
            name=take.name,
            source=str(path),
            sha256=take.sha256,
        )
    except RootError as e:
        raise PriorError(path, f"cannot normalise: {e}") from None


def expand_sources(sources: Iterable[str | Path]) -> list[tuple[Path, bool]]:
    """(file, named explicitly) for every C3D file given or found (recursively) in a folder."""
    out: list[tuple[Path, bool]] = []
    for s in sources:
        p = Path(s).expanduser().absolute()
        if p.is_dir():
            # not only regular files: a pipe or a dead link named .c3d is skipped with its reason, never unseen
            found = sorted(q for q in p.rglob("*") if q.suffix.lower() == ".c3d" and not q.is_dir())
            if not found:
                raise PriorError(p, "folder contains no .c3d files")
            out.extend((q, False) for q in found)
        elif p.exists():
            out.append((p, True))
        else:
            raise PriorError(p, "no such file or folder")
    return out


def reference_layout(path: Path) -> tuple[list[str], tuple[str, ...]]:
    """Marker columns and root cluster of a new database, taken from its first source."""
    from mocapfill_gui.core.take import load_take

    try:
        take = load_take(path)
    except TakeError as e:
        raise PriorError(e.path, e.problem) from None
    labels = list(dict.fromkeys(usable_labels(take.positions, take.canonical)))  # one actor's, where several are
    if len(labels) < 3:
        raise PriorError(path, "has fewer than three labelled markers; cannot start a database from it")
    try:
        return labels, find_root_cluster(take.positions[:, [take.canonical.index(x) for x in labels]], labels)
    except RootError as e:
        raise PriorError(path, f"cannot normalise: {e}") from None


Report = Callable[[float, str], None]


Normalised = Chunk | PriorError
Results = Iterator[tuple[int, Normalised]]
Mapper = Callable[[list[Path], list[str], tuple[str, ...], str], Results]
"""mapper(files, labels, cluster, against) yields (index into files, chunk or the reason it does not fit),
in any order; ``mocapfill prior build --workers`` passes one that runs on a Dask cluster."""


def normalise_file(path: Path, db_labels: list[str], cluster: tuple[str, ...], against: str) -> Normalised:
    """``chunk_from_file``, with a refusal returned rather than raised (a worker's task)."""
    try:
        return chunk_from_file(path, db_labels, cluster, against)
    except PriorError as e:
        return e


def _in_turn(files: list[Path], labels: list[str], cluster: tuple[str, ...], against: str) -> Results:
    """Here, one file after the other; small files share a guarded reader child (core/loading/batch.py),
    which each file's bounds still hold for."""
    from mocapfill_gui.core.loading import load_takes

    for i, got in load_takes(files):
        if isinstance(got, TakeError):
            yield i, PriorError(got.path, got.problem)
            continue
        try:
            yield i, chunk_from_take(got, files[i], labels, cluster, against)
        except PriorError as e:
            yield i, e


def add_sources(
    db: PriorDatabase,
    files: list[tuple[Path, bool]],
    against: str,
    progress: Report | None,
    cancel: Callable[[], bool] | None = None,
    mapper: Mapper | None = None,
) -> list[Chunk]:
    """Normalise ``files`` (``mapper``: where; default one after the other here) and append them in
    the order given, whatever order they finish in, so a database is the same however it was built."""
    known = {c.sha256 for c in db.chunks}
    new: list[Chunk] = []
    results: dict[int, Normalised] = {}
    done = 0
    for i, r in (mapper or _in_turn)([p for p, _ in files], db.labels, db.cluster, against):
        if cancel and cancel():
            raise Cancelled()
        results[i] = r
        done += 1
        if progress:
            progress(done / max(len(files), 1), f"read prior take {done} of {len(files)} ({files[i][0].name})")
    for i, (p, explicit) in enumerate(files):
        chunk = results[i]
        if isinstance(chunk, PriorError):
            if explicit:
                raise chunk
            db.skipped.append(str(chunk))
            log.info("prior: skipped %s", chunk)
            continue
        log.info("prior: normalised %s (%d frames)", p, chunk.n_frames)
        if chunk.sha256 in known:
            db.skipped.append(f"{p}: already in the database")
            continue
        known.add(chunk.sha256)
        db.chunks.append(chunk)
        new.append(chunk)
    return new


def _first_layout(files: list[tuple[Path, bool]]) -> tuple[list[str], tuple[str, ...]]:
    """The reference layout of the first source that can give one: a file found in a folder that
    cannot (damaged, cut short, a dead link) is skipped later with its reason, as any other."""
    first: PriorError | None = None
    for path, explicit in files:
        try:
            return reference_layout(path)
        except PriorError as e:
            if explicit:
                raise
            first = first or e
    assert first is not None
    raise first


def build_database(
    sources: Iterable[str | Path],
    labels: list[str] | None = None,
    cluster: tuple[str, ...] | None = None,
    progress: Report | None = None,
    cancel: Callable[[], bool] | None = None,
    mapper: Mapper | None = None,
) -> PriorDatabase:
    """An in-memory database from C3D files and folders.

    ``labels``/``cluster`` default to those of the first source; pass the take's own to
    build a prior for that take. Explicitly named files that do not fit raise
    ``PriorError``; files found in folders that do not fit are skipped and listed in
    ``db.skipped``.
    """
    files = expand_sources(sources)
    if not files:
        raise PriorError("(no sources)", "no prior takes given")
    against = "the take" if labels is not None else "the database"
    if labels is None:
        labels, found = _first_layout(files)
        cluster = cluster or found
    if cluster is None:
        raise PriorError("(database)", "no root cluster given for the database")
    db = PriorDatabase(list(labels), tuple(cluster))
    add_sources(db, files, against, progress, cancel, mapper)
    if not db.chunks:
        raise PriorError(files[0][0], "no usable prior take: " + "; ".join(db.skipped))
    return db
