"""Which visible markers a neighbour search can use, when the prior's frames are partial.

A database pose is a neighbour only if it has every feature marker and every marker to fill.
A take from a new lab often has no complete frame at all (BTS.c3d: 52 % of its samples
missing), so asking for every visible marker leaves no neighbour. Instead the features are
taken in order of how rigidly they are tied to the markers to fill, and a marker joins only
while the poses having all of them stay at least ``KEEP`` of those having the targets: with a
complete database that is every visible marker, as before; with the take's own partial frames
it is the markers that are seen together with the ones to fill.
"""

from __future__ import annotations

import numpy as np

from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.prior.database import Chunk, PriorDatabase

KEEP = 0.5  # share of the poses having the targets that must survive every added feature
MIN_ROWS = 64  # fewer eligible poses than this: the search is not worth making

_COMPLETE: BuildCache[tuple, np.ndarray] = BuildCache(
    max_items=8192
)  # (M,) bools per chunk; a 1M-frame database has 323 chunks


def _complete_columns(chunk: Chunk) -> np.ndarray:
    """(M,) bool: columns present in every frame of the chunk (most of a database's)."""
    key = (chunk.name, chunk.sha256, chunk.n_frames)
    return _COMPLETE.get(key, lambda: np.asarray(np.asarray(chunk.present).all(axis=0), dtype=bool))


def count_rows(db: PriorDatabase, cols: list[int]) -> int:
    """Poses with every one of ``cols`` present."""
    total = 0
    c = np.asarray(cols, dtype=int)
    for chunk in db.chunks:
        if _complete_columns(chunk)[c].all():
            total += chunk.n_frames
        else:
            total += int(np.asarray(chunk.present)[:, c].all(axis=1).sum())
    return total


def choose_features(db: PriorDatabase, ordered: list[int], targets: list[int], keep: float = KEEP) -> list[int]:
    """The features among ``ordered`` (most wanted first) that keep enough poses with all of them.

    Returns them in database column order; empty if even the targets alone are too rare.
    """
    wanted = list(ordered) + list(targets)
    partial = [ch for ch in db.chunks if not _complete_columns(ch)[wanted].all()]
    if not partial:  # a complete database: every feature
        return sorted(ordered) if db.n_frames >= MIN_ROWS else []
    fixed = sum(ch.n_frames for ch in db.chunks if ch not in partial)
    presents = [np.asarray(ch.present) for ch in partial]
    masks = [p[:, targets].all(axis=1) for p in presents]
    base = fixed + sum(int(m.sum()) for m in masks)
    if base < MIN_ROWS:
        return []
    need = max(MIN_ROWS, int(np.ceil(keep * base)))
    chosen: list[int] = []
    for col in ordered:
        trial = [m & p[:, col] for m, p in zip(masks, presents)]
        if fixed + sum(int(t.sum()) for t in trial) >= need:
            masks = trial
            chosen.append(col)
    return sorted(chosen)
