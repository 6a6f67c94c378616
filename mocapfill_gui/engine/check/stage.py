"""The check stage: swaps, spikes and fragments of every actor, as findings a technician reviews.

Per actor, swaps are found first and exchanged back in a working copy, so their ends do not pass
for spikes; spikes are then found on the corrected trajectories; fragments last, against the
take's gaps. Each finding carries its fix, a confidence and the evidence in words.
"""

from __future__ import annotations

from collections.abc import Collection

import numpy as np

from mocapfill_gui.engine.api import FillContext, Progress
from mocapfill_gui.engine.check.actors import Actor, split_actors
from mocapfill_gui.engine.check.findings import KINDS, Finding, Kind
from mocapfill_gui.engine.check.fragments import find_fragments
from mocapfill_gui.engine.check.spikes import (
    CONFIRM_X,
    MIN_OFFSET_MM,
    MIN_TIE_GAIN,
    SpikeHypothesis,
    SpikeTester,
    find_spikes,
)
from mocapfill_gui.engine.check.swaps import REPORT_SCORE as SWAP_SCORE
from mocapfill_gui.engine.check.swaps import SwapHypothesis, SwapTester, find_swaps


def confidence(score: float, threshold: float) -> float:
    """How sure a finding is, from its gain: 0.5 at the reporting threshold, halving the doubt
    with every further threshold's worth of evidence (4x: 0.94, 7x: 0.99)."""
    return float(1.0 - 0.5 ** max(score / threshold, 0.0))


def _swap_finding(ctx: FillContext, actor: Actor, h: SwapHypothesis) -> Finding:
    a, b = int(actor.columns[h.a]), int(actor.columns[h.b])
    a, b = min(a, b), max(a, b)
    n = h.stop - h.start
    ends = f" and removes their jumps of {h.jump_mm:.0f} mm at the ends" if np.isfinite(h.jump_mm) else ""
    basis = (
        f"exchanging {ctx.name_of(a)} and {ctx.name_of(b)} over frames {ctx.frames_text(h.start, h.stop)} "
        f"mends their ties in {h.mended} of {n} frames{ends} (cost lower by {h.score:.0f}: "
        f"{h.tie_gain:.0f} ties, {h.jump_gain:.0f} jumps)"
    )
    return Finding(Kind.SWAP, h.start, h.stop, (a, b), confidence(h.score, SWAP_SCORE), basis, h.score)


def _spike_finding(ctx: FillContext, actor: Actor, h: SpikeHypothesis) -> Finding:
    m = int(actor.columns[h.marker])
    n = h.stop - h.start
    frames = f"{n} frame{'s' if n != 1 else ''}"
    if np.isfinite(h.off_segment_mm):
        why = (
            f"{h.off_segment_mm:.0f} mm off where its segment carries it, which a smooth bridge over them "
            f"meets within {h.bridge_off_mm:.0f} mm"
        )
    else:
        why = f"its ties break (their cost falls by {h.tie_gain:.0f} with the samples bridged)"
    basis = (
        f"{ctx.name_of(m)} jumps {h.offset_mm:.0f} mm off its path for {frames} ({ctx.frames_text(h.start, h.stop)}) "
        f"and comes back, {why}"
    )
    return Finding(Kind.SPIKE, h.start, h.stop, (m,), confidence(spike_margin(h), 1.0), basis, h.score)


def spike_margin(h: SpikeHypothesis) -> float:
    """How far a spike clears both of its tests (1: at the edge of one): its size against
    MIN_OFFSET_MM, and how much further off its segment the samples stand than the bridge against
    CONFIRM_X (or, by ties, its tie gain against MIN_TIE_GAIN)."""
    size = h.offset_mm / MIN_OFFSET_MM
    if np.isfinite(h.off_segment_mm):
        return min(size, h.off_segment_mm / max(h.bridge_off_mm, 1.0) / CONFIRM_X)
    return min(size, h.tie_gain / MIN_TIE_GAIN)


def check_take(ctx: FillContext, kinds: Collection[str] = KINDS, progress: Progress | None = None) -> list[Finding]:
    """Every finding of ``kinds`` in the take, in take order (by first frame, then marker)."""
    kinds = {Kind(k) for k in kinds}
    actors, loose = split_actors(ctx)
    out: list[Finding] = []
    for n, actor in enumerate(actors):
        if progress is not None:
            progress(n / max(1, len(actors) + 1), f"checking {actor.subject or 'the markers'}")
        broken, jumps = actor.suspects()
        if Kind.SWAP in kinds:
            swaps = find_swaps(SwapTester(actor.pos, actor.ties, actor.acc), broken | jumps)
            out.extend(_swap_finding(ctx, actor, h) for h in swaps)
            if swaps:  # the working copy now has them exchanged back
                broken, jumps = actor.suspects()
        if Kind.SPIKE in kinds:
            spikes = find_spikes(SpikeTester(actor.pos, actor.ties, actor.acc), jumps)
            out.extend(_spike_finding(ctx, actor, h) for h in spikes)
    if Kind.FRAGMENT in kinds and loose.size:
        if progress is not None:
            progress(len(actors) / max(1, len(actors) + 1), "matching unlabelled trajectories to gaps")
        out.extend(find_fragments(ctx, actors, loose))
    if progress is not None:
        progress(1.0, f"{len(out)} finding{'s' if len(out) != 1 else ''}")
    return sorted(out, key=lambda f: (f.start, f.markers))
