"""What a range is stated for: a lone gap, a group as one unit, or one marker inside a group.

Each is described by the same few numbers (``Subject``), made from the fills' facts
(``features.FillFacts``); the calibration's models read them by name (``FEATURES``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mocapfill_gui.engine.ranges.features import FillFacts

LEVELS = ("gap", "group", "member")
TINY = 1e-6  # a zero error or estimate, in the take's units (logs need a floor)


@dataclass(frozen=True)
class Subject:
    """A lone gap, a group or a member: its method, length and evidence (take's units)."""

    level: str  # one of LEVELS
    method: str
    seconds: float
    reach_s: float
    one_sided: bool
    size: int  # gaps in its group
    estimate: float
    tests: tuple[float, ...]
    k: int | None
    mobility: float
    speed: float
    to_mm: float
    chord: float | None = None  # features.chord_bow (a group's: the members' RMS)
    group: Subject | None = None  # a member's group


def _rms(values: Sequence[float], weights: Sequence[float]) -> float:
    w = np.asarray(weights, float)
    return float(np.sqrt(np.sum(np.asarray(values, float) ** 2 * w) / np.sum(w)))


def lone(f: FillFacts) -> Subject | None:
    if f.estimate is None:
        return None
    return Subject("gap", f.method, f.seconds, f.reach_s, f.one_sided, 1, f.estimate, f.tests, f.k, f.mobility,
                   f.local_speed, f.to_mm, f.chord)  # fmt: skip


def group(members: Sequence[FillFacts], frames: Sequence[int]) -> Subject | None:
    """The group of ``members`` (each with its gap's length in frames) as one unit; None
    without a group figure. Its tests: per test, the frame-weighted RMS over the members that
    ran as many (auto's rounds and the hold-outs hide the whole pattern at once)."""
    f0 = members[0]
    est = f0.group_estimate
    if est is None or any(f.group_estimate is None for f in members):
        return None
    n = min(len(f.tests) for f in members)
    tests = tuple(_rms([f.tests[i] for f in members], frames) for i in range(n))
    return Subject(
        "group",
        f0.method,
        f0.group_seconds,
        max(f.reach_s for f in members),
        any(f.one_sided for f in members),
        len(members),
        float(est),
        tests,
        f0.k,
        _rms([f.mobility for f in members], frames),
        _rms([f.local_speed for f in members], frames),
        f0.to_mm,
        None if any(f.chord is None for f in members) else _rms([f.chord or 0.0 for f in members], frames),
    )


def member(f: FillFacts, of: Subject) -> Subject | None:
    if f.estimate is None:
        return None
    return Subject("member", f.method, f.seconds, f.reach_s, f.one_sided, of.size, f.estimate, f.tests, f.k,
                   f.mobility, f.local_speed, f.to_mm, f.chord, of)  # fmt: skip


def _log(v: float) -> float:
    return float(np.log(max(float(v), TINY)))


def _tests(s: Subject) -> float:
    return _rms(s.tests, [1.0] * len(s.tests)) if s.tests else s.estimate


def test_spread(s: Subject) -> float:
    """How much the local tests disagree (log-sd; 0 with fewer than two)."""
    if len(s.tests) < 2:
        return 0.0
    return float(np.std(np.log(np.maximum(s.tests, TINY)), ddof=1))


def _g(s: Subject) -> Subject:
    assert s.group is not None, "a member's feature asked of a lone gap"
    return s.group


FEATURES: dict[str, Callable[[Subject], float]] = {
    "log_estimate": lambda s: _log(s.estimate),
    "log_tests": lambda s: _log(_tests(s)),
    "test_spread": test_spread,
    "log_seconds": lambda s: _log(s.seconds),
    "log_reach": lambda s: _log(s.reach_s),
    "one_sided": lambda s: float(s.one_sided),
    "log_size": lambda s: _log(s.size),
    "log_k": lambda s: _log((s.k or 32) / 32),
    "log_mobility": lambda s: _log(s.mobility),
    "log_speed": lambda s: _log(s.speed),
    "log_mm": lambda s: _log(s.estimate * s.to_mm),
    "log_chord": lambda s: _log(s.chord if s.chord is not None else s.estimate),
    # a member against its group: its own estimate, tests and motion over the group's
    "share_estimate": lambda s: _log(s.estimate) - _log(_g(s).estimate),
    "share_tests": lambda s: _log(_tests(s)) - _log(_tests(_g(s))),
    "share_mobility": lambda s: _log(s.mobility) - _log(_g(s).mobility),
    "share_speed": lambda s: _log(s.speed) - _log(_g(s).speed),
    "share_chord": lambda s: FEATURES["log_chord"](s) - FEATURES["log_chord"](_g(s)),
}


def vector(s: Subject, names: Sequence[str]) -> np.ndarray:
    return np.array([FEATURES[n](s) for n in names], float)
