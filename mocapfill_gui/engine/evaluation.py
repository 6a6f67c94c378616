"""Cut known gaps into complete data and measure how well a method recovers them.

Shared by the accuracy benchmark, the speed benchmark and the tests, so that "both arms 2 s"
or "scattered 8%" mean the same thing everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.core.gaps import Gap, find_gaps
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill

BODY_PARTS: dict[str, tuple[str, ...]] = {
    "left arm": ("LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN"),
    "right arm": ("RSHO", "RUPA", "RELB", "RFRM", "RWRA", "RWRB", "RFIN"),
    "left leg": ("LTHI", "LKNE", "LSHN", "LANK", "LHEE", "LTOE", "LMT5"),
    "head": ("LFHD", "RFHD", "LBHD", "RBHD"),
}
BODY_PARTS["both arms"] = BODY_PARTS["left arm"] + BODY_PARTS["right arm"]


def labelled_only(ctx: FillContext) -> FillContext:
    """Drop unlabelled points (``*0``, ``*1``...): in HDM05 they duplicate real markers, so a
    benchmark that hides a marker but keeps its copy would measure nothing."""
    keep = [i for i, l in enumerate(ctx.labels) if not l.startswith("*")]
    return ctx.select(keep)


@dataclass
class Cut:
    """Gaps cut into a context: the context with them missing, and the truth."""

    ctx: FillContext
    gaps: list[Gap]
    truth: np.ndarray  # the original positions


def _visible_window(visible: np.ndarray, markers: list[int], length: int, rng, margin: int = 1) -> int | None:
    """A random start where ``markers`` are seen for ``length`` frames plus a border."""
    n = visible.shape[0]
    ok = visible[:, markers].all(axis=1).astype(np.int32)
    span = length + 2 * margin
    if n < span:
        return None
    c = np.concatenate(([0], np.cumsum(ok)))
    starts = np.flatnonzero(c[span:] - c[:-span] == span)
    if starts.size == 0:
        return None
    return int(rng.choice(starts)) + margin


def cut_markers(ctx: FillContext, labels: tuple[str, ...] | list[str], seconds: float, rng) -> Cut | None:
    """Hide ``labels`` together for ``seconds`` at a random place where all are visible."""
    markers = [ctx.labels.index(l) for l in labels if l in ctx.labels]
    if not markers:
        return None
    length = max(1, int(round(seconds * ctx.rate)))
    visible = ~np.isnan(ctx.positions).any(axis=2)
    start = _visible_window(visible, markers, length, rng)
    if start is None:
        return None
    return cut_at(ctx, markers, start, start + length)


def segment_of(ctx: FillContext, marker: int, size: int) -> list[int]:
    """``marker`` and the ``size - 1`` markers whose distance to it varies least: its segment,
    found without knowing the marker set."""
    if size <= 1:
        return [marker]
    d = np.linalg.norm(ctx.positions - ctx.positions[:, marker : marker + 1], axis=2)  # (frames, M)
    seen = np.isfinite(d)
    count = seen.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(seen, d, 0).sum(axis=0) / count
        var = np.where(seen, (d - mean) ** 2, 0).sum(axis=0) / count
        rel = np.sqrt(var) / mean
    rel[(count < max(10, 0.2 * len(d))) | ~np.isfinite(rel)] = np.inf
    rel[marker] = np.inf
    rel[[i for i, lab in enumerate(ctx.labels) if lab.startswith("*")]] = np.inf
    partners = [int(j) for j in np.argsort(rel)[: size - 1] if np.isfinite(rel[j])]
    return [marker] + partners


def cut_segment(ctx: FillContext, size: int, seconds: float, rng) -> Cut | None:
    """Hide a random marker and its segment (``segment_of``) together for ``seconds``, where all
    are visible; for takes whose marker set has no names the benchmark knows."""
    visible = ~np.isnan(ctx.positions).any(axis=2)
    length = max(1, int(round(seconds * ctx.rate)))
    candidates = [i for i, lab in enumerate(ctx.labels) if not lab.startswith("*") and visible[:, i].sum() > length]
    for _ in range(20):
        if not candidates:
            return None
        markers = segment_of(ctx, int(rng.choice(candidates)), size)
        start = _visible_window(visible, markers, length, rng)
        if start is not None:
            return cut_at(ctx, markers, start, start + length)
    return None


def cut_at(ctx: FillContext, markers: list[int], start: int, stop: int) -> Cut:
    """Hide marker indices ``markers`` over frames ``start:stop`` (within the take: a gap past its
    end would ask a method for frames that do not exist)."""
    start, stop = max(0, int(start)), min(int(stop), ctx.n_frames)
    if stop <= start:
        raise ValueError(f"frames {start}:{stop} are not inside the take's {ctx.n_frames} frames")
    pos = ctx.positions.copy()
    pos[start:stop, markers] = np.nan
    return Cut(replace(ctx, positions=pos), [Gap(m, start, stop) for m in sorted(markers)], ctx.positions)


def cut_scattered(ctx: FillContext, fraction: float, mean_s: float, rng) -> Cut:
    """Occlusions on random markers, lengths ~ exponential(mean_s), until ``fraction`` of the
    visible samples is hidden. Each cut keeps a visible sample on both sides."""
    pos = ctx.positions.copy()
    visible = ~np.isnan(pos).any(axis=2)
    n, m = visible.shape
    target = int(fraction * visible.sum())
    hidden = 0
    attempts = 0
    while hidden < target and attempts < 100 * max(1, target):
        attempts += 1
        length = max(1, int(round(rng.exponential(mean_s) * ctx.rate)))
        marker = int(rng.integers(m))
        start = int(rng.integers(1, max(2, n - length - 1)))
        if start + length + 1 > n or not visible[start - 1 : start + length + 1, marker].all():
            continue
        visible[start : start + length, marker] = False
        pos[start : start + length, marker] = np.nan
        hidden += length
    from mocapfill_gui.core.gaps import runs

    orig_missing = np.isnan(ctx.positions).any(axis=2)
    gaps = []
    for mk in range(m):
        for a, b in runs(~visible[:, mk] & ~orig_missing[:, mk]):
            gaps.append(Gap(mk, a, b))
    return Cut(replace(ctx, positions=pos), sorted(gaps), ctx.positions)


def cut_hard(ctx: FillContext, rng, fraction: float = 0.25, frames: int = 1000) -> Cut:
    """A hard take for auto: the first ``frames`` of ``ctx`` with three body parts (a marker and
    its segment, ``segment_of``) vanishing together, one from the take's start, one until its
    end and one in the middle, each member for its own length (a tenth to a quarter of the
    take), and then scattered occlusions (``cut_scattered``) until ``fraction`` of the visible
    samples is hidden. The gaps are every missing run, the take's own ones among them."""
    ctx = replace(ctx, positions=ctx.positions[:frames])
    pos = ctx.positions.copy()
    n = len(pos)
    seen = ~np.isnan(pos).any(axis=2)
    often = [i for i in range(ctx.n_markers) if seen[:, i].mean() > 0.5 and not ctx.labels[i].startswith("*")]
    rng.shuffle(often)
    size = min(6, max(2, ctx.n_markers // 6))
    for where, marker in zip(("start", "end", "middle"), often):
        for m in segment_of(ctx, marker, size):
            length = int(rng.integers(n // 10, n // 4))
            if where == "start":
                pos[:length, m] = np.nan
            elif where == "end":
                pos[n - length :, m] = np.nan
            else:
                a = n // 2 + int(rng.integers(-(n // 20), n // 20 + 1))
                pos[a : a + n // 6, m] = np.nan
    cut = cut_scattered(replace(ctx, positions=pos), fraction, 0.4, rng)
    return Cut(cut.ctx, find_gaps(cut.ctx.positions).gaps, ctx.positions)


@dataclass
class Score:
    rmse: float  # RMS of the 3-D error over the removed samples that were filled
    filled: int
    removed: int

    @property
    def unfilled_fraction(self) -> float:
        return 1 - self.filled / self.removed if self.removed else 0.0


def score(cut: Cut, outcomes) -> Score:
    sq, filled = 0.0, 0
    for o in outcomes:
        if isinstance(o, GapFill):
            d = o.values - cut.truth[o.gap.start : o.gap.stop, o.gap.marker]
            sq += float((d**2).sum())
            filled += o.gap.frames
    removed = sum(g.frames for g in cut.gaps)
    return Score(float(np.sqrt(sq / filled)) if filled else float("nan"), filled, removed)


def evaluate(cut: Cut, options: FillOptions, progress=None, cancel=None) -> Score:
    from mocapfill_gui.engine.dispatch import fill_gaps

    return score(cut, fill_gaps(cut.ctx, cut.gaps, options, progress, cancel))
