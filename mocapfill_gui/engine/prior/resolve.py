"""Turn ``FillOptions.prior`` (a database, paths, or None) into the database one fill uses.

Paths may name saved databases, C3D files or folders of them; C3D sources are normalised
into an in-memory database with the take's own marker columns. Results are cached by
path, size and mtime, so repeated fills (GUI, benchmarks) do not re-read the same takes.
The take's own frames join as an extra, unsaved chunk when ``self_prior`` is on.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from mocapfill_gui.engine.api import FillContext, FillOptions
from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.prior.database import (
    PriorDatabase,
    PriorError,
    build_database,
    check_shared,
    make_chunk,
    usable_labels,
)
from mocapfill_gui.engine.prior.normalise import RootError, find_root_cluster
from mocapfill_gui.engine.prior.storage import load_database

_CACHE: BuildCache[tuple, PriorDatabase] = BuildCache(max_items=8)
OWN_FRAMES = "self-"  # the checksum's prefix of the chunk of the take's own frames (one row per take frame)


def _stamp(p: Path) -> tuple:
    target = p / "manifest.json" if p.is_dir() and (p / "manifest.json").exists() else p
    try:
        st = target.stat()
    except OSError:
        return (str(p), None)
    return (str(p), st.st_size, st.st_mtime_ns)


def _is_database(p: Path) -> bool:
    manifest = p / "manifest.json"  # a pipe or a dead link there too: the database then says what is wrong
    return p.is_dir() and (manifest.exists() or manifest.is_symlink())


def _from_paths(
    paths: list[str], take_labels: list[str], cluster: tuple[str, ...], progress=None, cancel=None
) -> PriorDatabase:
    resolved = [Path(s).expanduser().absolute() for s in paths]
    key = (tuple(_stamp(p) for p in resolved), tuple(take_labels), cluster)
    return _CACHE.get(key, lambda: _read_paths(resolved, take_labels, cluster, progress, cancel), cancel=cancel)


def _read_paths(
    resolved: list[Path], take_labels: list[str], cluster: tuple[str, ...], progress=None, cancel=None
) -> PriorDatabase:
    dbs = [load_database(p) for p in resolved if _is_database(p)]
    files = [p for p in resolved if not _is_database(p)]
    if dbs:
        base = dbs[0]
        for other in dbs[1:]:
            if other.labels != base.labels or other.cluster != base.cluster:
                raise PriorError(
                    other.path, f"has other marker columns than {base.path}; merge them with 'mocapfill prior add'"
                )
        merged = PriorDatabase(base.labels, base.cluster, base.units, [c for d in dbs for c in d.chunks], base.path)
        merged.uid = "+".join(d.uid for d in dbs)
        if files:
            more = build_database(files, merged.labels, merged.cluster, progress, cancel)
            merged.chunks += more.chunks
            merged.skipped += more.skipped
            merged.uid += "+" + more.uid
        db = merged
    else:
        db = build_database(files, take_labels, cluster, progress, cancel)
    return db


def self_chunk(ctx: FillContext, db_labels: list[str], cluster: tuple[str, ...], units: str):
    digest = hashlib.sha256(np.ascontiguousarray(ctx.positions).tobytes()).hexdigest()
    return make_chunk(
        ctx.positions,
        ctx.labels,
        ctx.rate,
        db_labels,
        cluster,
        units=units,
        name=f"{ctx.name or 'take'} (own frames)",
        source=ctx.source_path or "(the take)",
        sha256=OWN_FRAMES + digest,
        keep_acc=False,  # never saved
    )


def _take_cluster(ctx: FillContext, take_labels: list[str], where: str) -> tuple[str, ...]:
    """The take's root cluster among the markers that can be database columns."""
    cols = [ctx.labels.index(lab) for lab in take_labels]
    try:
        return find_root_cluster(ctx.positions[:, cols], take_labels)
    except RootError as e:
        raise PriorError(where, f"cannot place the take's root: {e}") from None


def resolve_prior(prior, ctx: FillContext, options: FillOptions, progress=None, cancel=None) -> PriorDatabase:
    """The database for filling ``ctx``: ``prior`` plus, if enabled, the take's own frames.

    Raises ``PriorError`` naming the file when a prior source cannot be used, or when there
    is no prior at all. ``progress(fraction, message)`` and ``cancel()`` reach the reading of
    C3D sources (a cached database reports nothing).
    """
    take_labels = usable_labels(ctx.positions, ctx.labels)
    where = str(ctx.source_path or ctx.name or "the take")
    if isinstance(prior, PriorDatabase):
        db = prior
    elif prior is None or (isinstance(prior, (list, tuple)) and not prior):
        db = None
    else:
        paths = [str(prior)] if isinstance(prior, (str, Path)) else [str(p) for p in prior]
        db = _from_paths(paths, take_labels, _take_cluster(ctx, take_labels, where), progress, cancel)
    if db is not None:
        check_shared(where, take_labels, db.labels, db.cluster, f"the prior database {db.name}")
    if options.self_prior:
        if db is None:
            db = PriorDatabase(take_labels, _take_cluster(ctx, take_labels, where))
            db.uid = "self"
        try:
            chunk = self_chunk(ctx, db.labels, db.cluster, ctx.units)
        except RootError as e:
            raise PriorError(where, f"cannot place the take's root: {e}") from None
        db = db.with_chunk(chunk)
    if db is None:
        raise PriorError(where, "no prior database given and the take's own frames are switched off (self_prior)")
    return db
