"""Every fill method in one table: name, family, what it needs, how it is shown, how it runs.

The dispatcher, the CLI's choices, the fill panel, ``auto`` and the tests all read this table,
so a method is added (or renamed) in one place.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import partial

from mocapfill_gui.engine.api import MethodRunner
from mocapfill_gui.engine.auto.choice import Candidate, run_auto
from mocapfill_gui.engine.classic.fills import run_linear, run_pattern, run_rigid, run_spline
from mocapfill_gui.engine.label_map import with_label_map
from mocapfill_gui.engine.prior.fill import run_prior
from mocapfill_gui.engine.prior.reuse import resolved as resolved_prior


class Family(StrEnum):
    CLASSIC = "classic"  # from the take alone: interpolation and donor markers
    PRIOR = "prior"  # data-driven, from a database of poses (and the take's own frames)
    AUTO = "auto"  # chooses among the others per gap group


@dataclass(frozen=True)
class MethodInfo:
    name: str
    family: Family
    display: str
    help: str
    run: MethodRunner
    min_donors: int = 0  # donors the user may name; 0 = the method takes none
    max_donors: int | None = None
    uses_prior: bool = False  # k, weights and the prior database apply

    @property
    def takes_donors(self) -> bool:
        return self.min_donors > 0


_BASE = [
    MethodInfo(
        "prior",
        Family.PRIOR,
        "prior (data-driven)",
        "k nearest database poses on the visible markers, then pose + motion + smoothness solved exactly",
        with_label_map(run_prior),  # the database is matched by label, through the user's label map
        uses_prior=True,
    ),
    MethodInfo(
        "rigid",
        Family.CLASSIC,
        "rigid body",
        "carried by three or more markers on the same segment, fitted at both borders",
        run_rigid,
        min_donors=3,
    ),
    MethodInfo(
        "pattern",
        Family.CLASSIC,
        "pattern",
        "follows the shape of the best-correlated donor visible through the gap",
        run_pattern,
        min_donors=1,
        max_donors=1,
    ),
    MethodInfo("spline", Family.CLASSIC, "cubic spline", "cubic spline through the samples around the gap", run_spline),
    MethodInfo("linear", Family.CLASSIC, "linear", "straight line between the samples that border the gap", run_linear),
]
# methods that follow the body past a gap's only border; the others would continue it flat
EXTRAPOLATING = ("prior", "rigid")
# auto tests the classic methods first and the prior only where it can win; the prior is
# resolved once per test round (see engine/auto/choice.py)
_CANDIDATES: dict[str, Candidate] = {
    m.name: Candidate(
        m.run,
        costly=m.family == Family.PRIOR,
        share=resolved_prior if m.uses_prior else None,
        extrapolates=m.name in EXTRAPOLATING,
    )
    for m in _BASE
}

AUTO = MethodInfo(
    "auto",
    Family.AUTO,
    "auto (best per gap)",
    "hides the same pattern in visible data nearby, fills it with every method and uses the best",
    partial(run_auto, candidates=_CANDIDATES),
    uses_prior=True,
)

METHODS: dict[str, MethodInfo] = {m.name: m for m in [AUTO, *_BASE]}
"""In the order the fill panel offers them."""


def method(name: str) -> MethodInfo:
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"unknown fill method {name!r}; choose one of {', '.join(METHODS)}") from None


def names(family: Family | None = None) -> list[str]:
    return [m.name for m in METHODS.values() if family is None or m.family == family]


def donor_methods() -> tuple[str, ...]:
    return tuple(m.name for m in METHODS.values() if m.takes_donors)
