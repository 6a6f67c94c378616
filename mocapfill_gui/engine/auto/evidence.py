"""What ``auto`` keeps of its local tests for the method it chose: the test fills themselves.

A score says "12 mm"; the technician trusts it more having seen the same markers hidden in
nearby visible data, filled the same way, drawn over the real trajectory. So the chosen fill
carries, for its own marker, each test round's stretch and the chosen method's fill of it
(the blend's, for an averaged fill), with that stretch's RMS error computed exactly as the
score's (``scores.rmse_by_marker``). Only the chosen method's fills are kept, as float32.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import EVIDENCE_MAX_TESTS, Evidence, LocalTest

ROUND_WORDS = {
    (-1, False): "before the gap",
    (1, False): "after the gap",
    (-1, True): "further before",
    (1, True): "further after",
}
NOT_PLACED = "no visible stretch near the gap where its markers could be hidden to test a fill"


def stretch_error(values: np.ndarray, truth: np.ndarray, t: Gap) -> float:
    """RMS error of a test fill against the real samples, as ``scores.rmse_by_marker`` has it."""
    d = values - truth[t.start : t.stop, t.marker]
    return float(np.sqrt((d**2).sum() / t.frames))


def evidence(
    gap: Gap,
    method: str,
    rounds: Sequence[tuple[int, bool]],
    placed: Sequence[Sequence[Gap] | None],
    fills: Sequence[Mapping[Gap, np.ndarray] | None],
    truth: np.ndarray,
    why_untested: str = "",
) -> Evidence:
    """The tests of ``gap``'s marker in each round: ``placed[s]`` its group's test gaps of round
    ``s``, ``fills[s]`` the chosen method's fills of them; ``why_untested`` when it was not tested."""
    tests: list[LocalTest] = []
    for s, ts in enumerate(placed):
        got = fills[s] if s < len(fills) else None
        for t in ts or ():
            v = got.get(t) if got else None
            if t.marker != gap.marker or v is None:
                continue
            words = f"round {s + 1}: {ROUND_WORDS.get((rounds[s][0], rounds[s][1]), 'nearby')}"
            tests.append(LocalTest(t.start, t.stop, np.asarray(v, dtype=np.float32), stretch_error(v, truth, t), words))
    if tests:
        return Evidence(method, tuple(tests[:EVIDENCE_MAX_TESTS]))
    if why_untested:
        return Evidence(method, (), f"{method} was {why_untested}")
    if not any(placed):
        return Evidence(method, (), NOT_PLACED)
    return Evidence(method, (), f"{method} could not fill the stretches hidden near the gap")


def blended(
    weights: np.ndarray, members: Sequence[int], fills: Mapping[tuple[int, int], Mapping[Gap, np.ndarray]], s: int
) -> dict[Gap, np.ndarray]:
    """Round ``s``'s test fills of a blend: the members' fills weighted as ``average.blend`` does."""
    per = [fills.get((c, s), {}) for c in members]
    common = set(per[0]).intersection(*per[1:]) if per else set()
    out: dict[Gap, np.ndarray] = {}
    for t in common:
        mix = np.zeros_like(per[0][t], dtype=float)
        for c, f in zip(members, per):
            mix = mix + float(weights[c]) * f[t]  # the order and rounding of ``average.blend``'s sum
        out[t] = mix
    return out
