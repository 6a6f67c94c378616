"""Calibration cases cut into a lab's clean takes, whatever their marker set.

The kinds of gap a table must speak for, as the shared takes' benchmark cuts them: one marker
(0.25-4 s), a marker with its segment hidden together (3 and 7 markers, 1-4 s: a hand, a
forearm, a limb), and scattered short occlusions (8 % of the samples, 0.3 s on average). Each
case keeps its actor, so the table is learned leave-one-actor-out, and the takes of the other
actors as the prior a prior or auto fill may use.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.api import FillContext
from mocapfill_gui.engine.evaluation import Cut, cut_scattered, cut_segment
from mocapfill_gui.engine.ranges.collect import Case

Maker = Callable[[FillContext, np.random.Generator], Cut | None]


def _segment(size: int, seconds: float) -> Maker:
    return lambda ctx, rng: cut_segment(ctx, size, seconds, rng)


def _rows() -> list[tuple[str, Maker]]:
    out: list[tuple[str, Maker]] = [(f"one marker {s:g} s", _segment(1, s)) for s in (0.25, 1, 2, 4)]
    out += [(f"{n} markers {s:g} s", _segment(n, s)) for n in (3, 7) for s in (1, 2, 4)]
    out.append(("scattered", lambda ctx, rng: cut_scattered(ctx, 0.08, 0.3, rng)))
    return out


ROWS = tuple(name for name, _ in _rows())


@dataclass(frozen=True)
class ArchiveTake:
    path: str
    ctx: FillContext  # labelled markers only
    actor: str


def archive_cases(takes: Sequence[ArchiveTake], per_row: int, seed: int = 0) -> Iterator[Case]:
    """``per_row`` cases of every row in every take (scattered: one a take, it has hundreds of gaps)."""
    for name, make in _rows():
        for ti, t in enumerate(takes):
            prior = tuple(o.path for o in takes if o.actor != t.actor)
            for c in range(1 if name == "scattered" else per_row):
                rng = np.random.default_rng([seed, ti, c, zlib.crc32(name.encode())])
                cut = make(t.ctx, rng)
                if cut is not None and cut.gaps:
                    yield Case(cut, t.actor, name, f"{t.path}/{name}/{c}", prior)
