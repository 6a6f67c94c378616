"""Which other markers can lend their motion to a gap, and how well each would serve.

Pattern and rigid-body fills borrow the motion of markers that stay visible through the
gap. They are only as good as the assumption behind them, so donors are ranked by how
well that assumption held in the visible frames just around the gap:

- pattern fill assumes the target keeps a (slowly drifting) *offset vector* from the
  donor, so a donor is scored by how much that offset wandered around its per-side mean;
- rigid-body fill assumes target and donors sit on one rigid segment, so a donor is scored
  by how much its *distance* to the target varied (rotation of the segment is allowed); the
  few best are then combined into sets, and the set in whose own rigid frame the target
  scattered least wins (distance alone is fooled by ball joints).

Measured on 72 gaps cut into the complete CMU/HDM takes (every covering marker tried as
donor): the offset-vector score picked the best pattern donor in 75% of gaps (median regret
1.00, mean 1.15), a velocity-difference score 73% (1.11), distance constancy 46% (1.46).
Choosing rigid sets by scatter instead of by distance alone cut the knee's 4 s rigid-fill
error from 84-161 mm to 16-77 mm; three donors beat four (median 12 vs 19 mm on 4 s gaps).

Scores are RMS values in the take's units; lower is better. Only visible samples count.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import combinations

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillContext, FillError
from mocapfill_gui.engine.rigid_fit import rigid_fit

SCORE_WINDOW_S = 1.0  # visible time on each side of the gap that donors are judged on
MIN_SCORE_FRAMES = 3  # fewer shared visible frames than this and a donor cannot be judged
RIGID_POOL = 6  # best-by-distance donors among which rigid sets are tried
RIGID_SET_FRAMES = 30  # frames per side on which candidate rigid sets are compared
COLLINEAR_RATIO = 0.15  # second/first singular value of a donor triangle below this is a line
# donors judged per gap: every other marker of the marker sets in use (41-55); on a 300-marker
# take judging all of them for every gap cost the square of the markers, for markers metres away
MAX_DONORS = 64


@dataclass
class TakeView:
    """The take plus its visibility mask, computed once and shared by every gap of a run."""

    positions: np.ndarray
    visible: np.ndarray  # (frames, markers) True where all three coordinates are known
    labels: list[str]
    rate: float
    first_frame: int = 0  # the file's number of frame 0, for the messages a person reads

    @classmethod
    def of(cls, ctx: FillContext) -> TakeView:
        pos = np.asarray(ctx.positions, dtype=float)
        return cls(pos, ~np.isnan(pos).any(axis=2), list(ctx.labels), float(ctx.rate), int(ctx.first_frame))

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @cached_property
    def ever_visible(self) -> np.ndarray:
        """(markers,) True for a marker seen somewhere: asked per gap, found once per run."""
        return np.asarray(self.visible.any(axis=0))

    def frames(self, seconds: float) -> int:
        return max(1, int(round(seconds * self.rate)))

    def label(self, m: int) -> str:
        return self.labels[m]

    def index(self, label: str) -> int:
        hits = [i for i, s in enumerate(self.labels) if s == label]
        if not hits:
            raise FillError(f"there is no marker named {label!r} in this take")
        if len(hits) > 1:
            raise FillError(f"the label {label!r} is used by {len(hits)} markers in this take; pick a unique one")
        return hits[0]


def check_gap(view: TakeView, gap: Gap) -> None:
    if not 0 <= gap.marker < len(view.labels):
        raise FillError(f"marker number {gap.marker} does not exist in this take")
    if not 0 <= gap.start < gap.stop <= view.n_frames:
        raise FillError(f"frames {gap.start}..{gap.stop} are outside the take (0..{view.n_frames})")
    if not view.ever_visible[gap.marker]:
        raise FillError(f"{view.label(gap.marker)} is never visible in this take, so there is nothing to fill from")


BORDER_STEP = 256  # frames looked at per step when searching for a border


def borders(view: TakeView, gap: Gap) -> tuple[int | None, int | None]:
    """Last visible frame of the target before the gap and first one after it (None: none).

    Searched outwards from the gap in growing steps, so the cost is the distance to the border,
    not the length of the take (called several times per gap and method: on a 120k-frame take
    with thousands of gaps a whole-take scan each time was quadratic)."""
    vis = view.visible[:, gap.marker]
    before = after = None
    hi, step = gap.start, BORDER_STEP
    while hi > 0 and before is None:
        lo = max(0, hi - step)
        hits = np.flatnonzero(vis[lo:hi])
        if hits.size:
            before = int(hits[-1]) + lo
        hi, step = lo, step * 4
    lo, step = gap.stop, BORDER_STEP
    while lo < len(vis) and after is None:
        hi = min(len(vis), lo + step)
        hits = np.flatnonzero(vis[lo:hi])
        if hits.size:
            after = int(hits[0]) + lo
        lo, step = hi, step * 4
    return before, after


def side_frames(view: TakeView, gap: Gap, markers: list[int], window: int) -> tuple[np.ndarray, np.ndarray]:
    """Frames within ``window`` of each border where the target and all ``markers`` are visible."""
    b, a = borders(view, gap)
    cols = [gap.marker, *markers]
    none = np.zeros(0, dtype=int)
    lo = max(0, b - window + 1) if b is not None else 0
    before = np.flatnonzero(view.visible[lo : b + 1, cols].all(axis=1)) + lo if b is not None else none
    after = np.flatnonzero(view.visible[a : a + window, cols].all(axis=1)) + a if a is not None else none
    return before, after


def covering_markers(view: TakeView, gap: Gap) -> np.ndarray:
    """Markers other than the target that are visible in every gap frame and at both borders;
    of more than ``MAX_DONORS``, the ``MAX_DONORS`` nearest the target at its border."""
    b, a = borders(view, gap)
    lo = gap.start if b is None else b
    hi = gap.stop if a is None else a + 1
    ok = np.asarray(view.visible[lo:hi].all(axis=0))
    ok[gap.marker] = False
    found = np.flatnonzero(ok)
    if found.size <= MAX_DONORS:
        return found
    at = b if b is not None else a
    dist = np.linalg.norm(view.positions[at, found] - view.positions[at, gap.marker], axis=1)
    return np.sort(found[np.argsort(dist, kind="stable")[:MAX_DONORS]])


def _score_frames(view: TakeView, gap: Gap, donors: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames near the gap where the target is visible; per donor: visible there, side (0 before, 1 after)."""
    w = view.frames(SCORE_WINDOW_S)
    b, a = borders(view, gap)
    parts, sides = [], []
    if b is not None:
        f = np.arange(max(0, b - w + 1), b + 1)
        parts.append(f)
        sides.append(np.zeros(f.size, dtype=int))
    if a is not None:
        f = np.arange(a, min(view.n_frames, a + w))
        parts.append(f)
        sides.append(np.ones(f.size, dtype=int))
    frames = np.concatenate(parts) if parts else np.zeros(0, dtype=int)
    side = np.concatenate(sides) if sides else np.zeros(0, dtype=int)
    keep = view.visible[frames, gap.marker]
    frames, side = frames[keep], side[keep]
    return frames, side, view.visible[np.ix_(frames, donors)]


def _per_side_spread(values: np.ndarray, ok: np.ndarray, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RMS deviation of ``values`` (frames, donors, d) from their per-side mean, over the ok frames."""
    total = np.zeros(values.shape[1])
    count = np.zeros(values.shape[1])
    for s in (0, 1):
        sel = side == s
        if not sel.any():
            continue
        v, m = values[sel], ok[sel].astype(float)
        n = m.sum(axis=0)
        mean = np.einsum("fd,fdk->dk", m, np.nan_to_num(v)) / np.maximum(n, 1)[:, None]
        dev = np.nansum((v - mean[None]) ** 2, axis=2) * m
        total += dev.sum(axis=0)
        count += n
    return np.sqrt(total / np.maximum(count, 1)), count


def score_donors(view: TakeView, gap: Gap, method: str) -> list[tuple[int, float]]:
    """(marker, score) of every usable donor, best (lowest) first."""
    donors = covering_markers(view, gap)
    if donors.size == 0:
        return []
    frames, side, ok = _score_frames(view, gap, donors)
    if frames.size == 0:
        return []
    target = view.positions[frames, gap.marker][:, None, :]
    others = view.positions[np.ix_(frames, donors)]
    if method == "pattern":
        values = target - others
    elif method == "rigid":
        values = np.linalg.norm(target - others, axis=2)[:, :, None]
    else:
        raise ValueError(f"method {method!r} takes no donors")
    spread, count = _per_side_spread(values, ok, side)
    good = count >= MIN_SCORE_FRAMES
    order = np.argsort(spread[good], kind="stable")
    return [(int(donors[good][i]), float(spread[good][i])) for i in order]


def non_collinear(points: np.ndarray) -> bool:
    """True if the donor cluster (n, 3) spans a plane well enough to fix a rotation."""
    return bool(_spread_out(points[None])[0])


def _spread_out(points: np.ndarray) -> np.ndarray:
    """``non_collinear`` for a stack of clusters (S, n, 3), in one call."""
    s = np.linalg.svd(points - points.mean(axis=1, keepdims=True), compute_uv=False)
    if s.shape[1] < 2:
        return np.zeros(len(points), dtype=bool)
    return (s[:, 1] > COLLINEAR_RATIO * s[:, 0]) & (s[:, 1] > 1e-9)


def rigid_sets(view: TakeView, gap: Gap, ranked: list[int], n: int, count: int = 1) -> list[tuple[list[int], float]]:
    """Up to ``count`` non-collinear sets of ``n`` donors, among the best-ranked few, that carry the
    target best, each with its scatter (best first).

    Constant distances alone are fooled by ball joints (a knee marker keeps its distance to
    the pelvis while the thigh swings), so each candidate set is judged by the scatter of the
    target in that set's own rigid frame over the visible frames around the gap.
    """
    pool = ranked[: max(RIGID_POOL, n + 2)]
    b, a = borders(view, gap)
    ref_frame = b if b is not None else a
    combos = np.array(list(combinations(pool, n)), dtype=np.int64).reshape(-1, n)
    spread = _spread_out(view.positions[ref_frame][combos]) if len(combos) else np.zeros(0, dtype=bool)
    sets = combos[spread]
    if not len(sets):
        return []
    scatter = _set_scatter(view, gap, sets)
    order = [int(i) for i in np.argsort(scatter, kind="stable") if np.isfinite(scatter[i])][:count]
    return [([int(m) for m in sets[i]], float(scatter[i])) for i in order]


def _set_scatter(view: TakeView, gap: Gap, sets: np.ndarray) -> np.ndarray:
    """(S,) scatter of the target in each donor set's rigid frame around the gap (inf: not judged)."""
    sets = np.asarray(sets, dtype=np.int64)
    n = sets.shape[1]
    b, a = borders(view, gap)
    ref_frame = b if b is not None else a
    frames, side, _ = _score_frames(view, gap, np.unique(sets))
    step = max(1, frames.size // (2 * RIGID_SET_FRAMES))  # rigidity shows as well on a subsample
    frames, side = frames[::step], side[::step]
    if frames.size == 0:
        return np.full(len(sets), np.inf)
    cur = view.positions[frames][:, sets]  # (F, S, n, 3)
    ok = view.visible[frames][:, sets].all(axis=2)  # (F, S)
    cur = np.where(np.isfinite(cur), cur, 0.0)
    ref = view.positions[ref_frame][sets]  # (S, n, 3)
    f_n, s_n = ok.shape
    r, t = rigid_fit(np.broadcast_to(ref, (f_n, s_n, n, 3)).reshape(-1, n, 3), cur.reshape(-1, n, 3))
    target = np.repeat(view.positions[frames, gap.marker], s_n, axis=0)
    local = np.einsum("fji,fj->fi", r, target - t).reshape(f_n, s_n, 3)
    spread, count = _per_side_spread(local, ok, side)
    return np.where(count >= MIN_SCORE_FRAMES, spread, np.inf)
