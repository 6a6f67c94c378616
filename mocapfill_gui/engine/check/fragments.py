"""Unlabelled fragments: a trajectory nobody named that continues a labelled marker through its gap.

A fragment is taken for marker m when it is seen (almost) exactly while m is missing -- it starts
and ends within a few frames of the gap's borders and does not run on far beyond them -- and when
it is where m should be: its ends continue m's own track carried on from each border (a parabola
through m's last samples there), and its shape follows the rigid-body prediction of m from its
segment (the classic rigid fill, ``engine/classic``) within a tolerance set by that prediction's
own estimated error, or, where the segment is no rigid body, keeps m's ties (``ties.py``); joined
to m's track closely at both ends, twice those tolerances do. Its recorded samples then beat any
fill. Of several fragments that fit one gap, the one furthest
inside its tolerances wins; a fragment serves one gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap, runs
from mocapfill_gui.engine.api import FillContext, FillError
from mocapfill_gui.engine.check.actors import SUSPECT_MEAN, Actor
from mocapfill_gui.engine.check.findings import Finding, Kind
from mocapfill_gui.engine.check.ties import penalty, tie_z
from mocapfill_gui.engine.classic.fills import fill_rigid

NEAR_FRAMES = 3  # a fragment may start or end this many frames from a gap's border ...
NEAR_SHARE = 0.1  # ... or this share of the gap's length, up to
NEAR_MAX_FRAMES = 12
TOLERANCE_MM = 15.0  # the fragment must follow the prediction within this RMS ...
TOLERANCE_X = 2.5  # ... or this many times the prediction's own estimated error
MAX_TOLERANCE_MM = 40.0  # a looser prediction than this needs both borders to agree
TIGHT_BORDER_MM = 10.0  # joined this closely at both ends ...
LOOSE_X = 2.0  # ... the shape may stray this many times its tolerances
CARRY_FRAMES = 6  # samples next to a border that m's track is carried on from
BORDER_MM = 15.0  # the fragment's ends within this of m's track carried on from its borders ...
BORDER_ACC_X = 10.0  # ... plus what this many times m's typical acceleration adds over the frames lost


@dataclass(frozen=True)
class _Match:
    fragment: int  # take marker
    start: int
    stop: int
    border_mm: float  # largest miss of the fragment's ends from m's own track carried on from its borders
    border_tol_mm: float
    rms_mm: float  # against the rigid prediction (nan: none could be made)
    tolerance_mm: float
    tie_cost: float  # mean tie penalty of the fragment as m (nan: too few ties seen)
    donors: tuple[str, ...] = ()

    two_sided: bool = False  # both borders of the gap had samples to continue

    @property
    def rigid_ok(self) -> bool:
        """Within the rigid prediction's tolerance; a loose prediction (a segment that is no rigid
        body, the knee on thigh and shank) counts only where the fragment continues m at both ends."""
        return bool(self.rms_mm <= self.tolerance_mm and (self.tolerance_mm <= MAX_TOLERANCE_MM or self.two_sided))

    @property
    def ties_ok(self) -> bool:
        return bool(self.tie_cost <= SUSPECT_MEAN)

    @property
    def joined_ok(self) -> bool:
        """Joined to m's track at both ends within TIGHT_BORDER_MM: then a shape within LOOSE_X of
        its tolerances is enough (a knee's rigid prediction across the joint errs beyond its own
        estimate; no other marker passes through m's path at both of its ends)."""
        if not (self.two_sided and self.border_mm <= TIGHT_BORDER_MM):
            return False
        return bool(self.rms_mm <= LOOSE_X * self.tolerance_mm or self.tie_cost <= LOOSE_X * SUSPECT_MEAN)

    @property
    def margin(self) -> float:
        """How far inside its tolerances the fragment stays (1: at the edge)."""
        shape = max(
            self.tolerance_mm / max(self.rms_mm, 0.1) if self.rigid_ok else 0.0,
            SUSPECT_MEAN / max(self.tie_cost, 0.01) if self.ties_ok else 0.0,
            TIGHT_BORDER_MM / max(self.border_mm, 0.1) / LOOSE_X if self.joined_ok else 0.0,
        )
        return min(shape, self.border_tol_mm / max(self.border_mm, 0.1))


def _near(gap: Gap) -> int:
    return int(min(NEAR_MAX_FRAMES, max(NEAR_FRAMES, round(NEAR_SHARE * gap.frames))))


def _pieces(vis: np.ndarray, gap: Gap, loose: np.ndarray) -> list[tuple[int, int, int]]:
    """(fragment, start, stop): runs of loose trajectories that cover the gap but for ``_near`` frames at
    each border and do not run on beyond it by more than that."""
    near = _near(gap)
    out = []
    for c in loose:
        if not vis[gap.start : gap.stop, c].any():
            continue
        for a, b in runs(vis[:, c]):
            lo, hi = max(a, gap.start), min(b, gap.stop)
            if hi - lo < 2:
                continue
            starts_near = lo - gap.start <= near and (gap.start - a <= near)
            ends_near = gap.stop - hi <= near and (b - gap.stop <= near)
            if starts_near and ends_near:
                out.append((int(c), lo, hi))
    return out


def _carried_on(track: np.ndarray, border: int, step: int, to: int) -> np.ndarray | None:
    """``track`` at frame ``to`` carried on from its last CARRY_FRAMES samples up to ``border`` (going
    back by ``step``): a least-squares parabola, so one noisy sample at the border does not throw it."""
    idx = np.array([border - k * step for k in range(CARRY_FRAMES)])
    idx = idx[(idx >= 0) & (idx < len(track))]
    if idx.size < 2 or idx[0] != border:
        return None
    x = track[idx]
    ok = np.isfinite(x).all(axis=1)
    ok &= np.cumprod(ok).astype(bool)  # the samples next to the border, up to the first missing one
    if ok.sum() < 2:
        return None
    t = (idx[ok] - border).astype(float)
    coef = np.polyfit(t, x[ok], min(2, int(ok.sum()) - 1))
    return np.array([np.polyval(coef[:, c], float(to - border)) for c in range(3)])


def _borders(actor: Actor, local: int, gap: Gap, frag: np.ndarray, lo: int, hi: int) -> tuple[float, float, int] | None:
    """(largest miss, its tolerance, borders judged) of the fragment's ends from m carried on from each
    border it has."""
    track = actor.pos[:, local]
    misses, tols = [], []
    acc = float(actor.acc[local])
    for border, step, to, sample in ((gap.start - 1, 1, lo, frag[0]), (gap.stop, -1, hi - 1, frag[-1])):
        pred = _carried_on(track, border, step, to)
        if pred is None:
            continue
        k = abs(to - border)
        misses.append(float(np.linalg.norm(sample - pred)))
        tols.append(BORDER_MM + 0.5 * BORDER_ACC_X * acc * k * k)
    if not misses:
        return None
    worst = int(np.argmax(np.asarray(misses) / np.asarray(tols)))
    return misses[worst], tols[worst], len(misses)


def _match(ctx: FillContext, actor: Actor, local: int, gap: Gap, piece: tuple[int, int, int]) -> _Match | None:
    """The fragment judged as marker m: its ends must continue m's own track at the borders, and its
    shape follow m's rigid prediction or keep m's ties."""
    c, lo, hi = piece
    frag = np.asarray(ctx.positions[lo:hi, c], float) * ctx.to_mm
    ends = _borders(actor, local, gap, frag, lo, hi)
    if ends is None or ends[0] > ends[1]:
        return None
    rms, tol = float("nan"), TOLERANCE_MM
    donors: tuple[str, ...] = ()
    try:
        fill = fill_rigid(ctx.select(actor.columns.tolist()), Gap(local, gap.start, gap.stop))
    except FillError:
        fill = None
    if fill is not None:
        pred = fill.values[lo - gap.start : hi - gap.start] * ctx.to_mm
        rms = float(np.sqrt(np.mean(np.sum((frag - pred) ** 2, axis=1))))
        q = float(fill.quality) * ctx.to_mm if fill.quality is not None and np.isfinite(fill.quality) else 0.0
        tol = max(TOLERANCE_MM, TOLERANCE_X * q)
        donors = fill.donors[:3]
    z = tie_z(actor.ties, actor.pos, local, frag, np.arange(lo, hi))
    seen = np.isfinite(z).sum(axis=1)
    cost = float(penalty(z).sum() / seen.sum()) if (seen >= 2).mean() >= 0.5 else float("nan")
    m = _Match(c, lo, hi, ends[0], ends[1], rms, tol, cost, donors, ends[2] == 2)
    return m if (m.rigid_ok or m.ties_ok or m.joined_ok) else None


def find_fragments(ctx: FillContext, actors: list[Actor], loose: np.ndarray) -> list[Finding]:
    vis = np.isfinite(ctx.positions).all(axis=2)
    found: list[tuple[Finding, tuple[int, int, int]]] = []
    for actor in actors:
        for local, m in enumerate(actor.columns):
            if vis[:, m].all() or not vis[:, m].any():
                continue
            for a, b in runs(~vis[:, m]):
                gap = Gap(int(m), a, b)
                matches = []
                for piece in _pieces(vis, gap, loose):
                    got = _match(ctx, actor, local, gap, piece)
                    if got is not None:
                        matches.append(got)
                if matches:
                    best = max(matches, key=lambda g: (g.margin, -g.fragment))
                    found.append((_finding(ctx, gap, best), (best.fragment, best.start, best.stop)))
    found.sort(key=lambda fp: -fp[0].confidence)
    out, used = [], set()
    for f, piece in found:
        if piece not in used:
            used.add(piece)
            out.append(f)
    return out


def _finding(ctx: FillContext, gap: Gap, m: _Match) -> Finding:
    name, frag = ctx.name_of(gap.marker), ctx.name_of(m.fragment)
    shape = []
    if m.rigid_ok:
        shape.append(
            f"follows the rigid prediction from {', '.join(m.donors)} within {m.rms_mm:.1f} mm RMS "
            f"(tolerance {m.tolerance_mm:.0f} mm)"
        )
    if m.ties_ok:
        shape.append(f"keeps {name}'s ties (mean cost {m.tie_cost:.2f}, {SUSPECT_MEAN:.2f} allowed)")
    if not shape:  # joined at both ends: the loose prediction only has to come near
        shape.append(
            f"stays within {LOOSE_X:g} x the tolerance of the rigid prediction from {', '.join(m.donors)} "
            f"({m.rms_mm:.1f} mm RMS, a segment that is no rigid body)"
            if np.isfinite(m.rms_mm) and m.rms_mm <= LOOSE_X * m.tolerance_mm
            else f"keeps {name}'s ties loosely (mean cost {m.tie_cost:.2f})"
        )
    basis = (
        f"unlabelled {frag} is seen over frames {ctx.frames_text(m.start, m.stop)} while {name} is missing "
        f"({ctx.frames_text(gap.start, gap.stop)}), continues {name}'s track at the borders within "
        f"{m.border_mm:.0f} mm ({m.border_tol_mm:.0f} allowed) and {' and '.join(shape)}"
    )
    conf = float(1.0 - 0.5 ** min(m.margin, 20.0))
    return Finding(Kind.FRAGMENT, m.start, m.stop, (m.fragment, gap.marker), conf, basis, float(m.margin))
