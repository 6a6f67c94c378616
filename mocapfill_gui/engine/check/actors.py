"""The take split into actors for the check: each actor's own markers, ties and motion scales.

Ties are learned per actor, so one actor's markers are never judged by another's; markers of
nobody, ``*N`` labels and markers outside an actor's known marker set are no actor's: they are
the unlabelled trajectories a fragment can come from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.markersets import KNOWN_SETS
from mocapfill_gui.engine.api import FillContext
from mocapfill_gui.engine.check.motion import acc_scale, jump_cost
from mocapfill_gui.engine.check.ties import Ties, broken_ties, learn_ties

MIN_SEEN_FRACTION = 0.05  # a marker seen in fewer frames than this share is a fragment, not a member
SUSPECT_MEAN = np.log1p((4.0 / 3.0) ** 2)  # mean tie penalty of a marker this high: its ties break
SUSPECT_ONE_Z = 8.0  # ... or one tie strays this many spreads
SUSPECT_JUMP = np.log1p(16.0)  # a second difference this costly: the trajectory jumps


def is_unlabelled(label: str) -> bool:
    """``*12`` (Vicon, HDM05), ``Unlabeled 3`` (QTM) and the like: a trajectory nobody named."""
    low = label.strip().lower()
    return low.startswith(("*", "unlabel")) or low == ""


@dataclass
class Actor:
    """One subject's labelled markers, in mm; ``pos`` is a working copy the check may correct."""

    subject: str
    columns: np.ndarray  # marker numbers in the take
    pos: np.ndarray  # (frames, C, 3) mm
    ties: Ties
    acc: np.ndarray  # (C,) typical second difference (mm)

    def suspects(self) -> tuple[np.ndarray, np.ndarray]:
        """(frames, C) masks: frames where a marker's ties break, and where its trajectory jumps."""
        broken = broken_ties(self.ties, self.pos, SUSPECT_MEAN, SUSPECT_ONE_Z)
        acc = np.full(self.pos.shape, np.nan)
        acc[1:-1] = self.pos[2:] - 2 * self.pos[1:-1] + self.pos[:-2]
        jumps = jump_cost(acc, self.acc[None, :]) > SUSPECT_JUMP
        return broken, jumps


def _outside_known_set(canonical: list[str]) -> set[int]:
    """Markers of an actor whose set is a known one but who are not in it (``RBAC-1`` beside the CMU set)."""
    have = set(canonical)
    for _, members in KNOWN_SETS:
        if len(have & members) >= 0.9 * len(members):
            return {i for i, c in enumerate(canonical) if c not in members}
    return set()


def split_actors(ctx: FillContext) -> tuple[list[Actor], np.ndarray]:
    """The actors of ``ctx`` and the markers that belong to none (candidate fragments)."""
    n = ctx.n_markers
    subjects = list(ctx.subjects) if ctx.subjects else [""] * n
    seen = np.isfinite(ctx.positions).all(axis=2).mean(axis=0) if ctx.n_frames else np.zeros(n)
    loose = {i for i in range(n) if is_unlabelled(ctx.labels[i]) or seen[i] < MIN_SEEN_FRACTION}
    named = {s for s in subjects if s}
    if named:
        loose |= {i for i in range(n) if not subjects[i]}
    actors = []
    for s in dict.fromkeys(subjects):
        if named and not s:
            continue
        cols = [i for i in range(n) if subjects[i] == s and i not in loose]
        outside = _outside_known_set([ctx.labels[i] for i in cols])
        loose |= {cols[k] for k in outside}
        cols = [c for k, c in enumerate(cols) if k not in outside]
        if len(cols) < 2:
            loose |= set(cols)
            continue
        pos = np.asarray(ctx.positions[:, cols], dtype=float) * ctx.to_mm
        actors.append(Actor(s, np.asarray(cols), pos, learn_ties(pos), acc_scale(pos)))
    return actors, np.array(sorted(loose), dtype=np.int64)
