"""Every fill method in one table: name, family, what it needs, how it is shown, how it runs.

The dispatcher, the CLI's choices, the fill panel, ``auto`` and the tests all read this table,
so a method is added (or renamed) in one place. The table imports no method: each one's code
(numpy, scipy, the prior's index) is imported the first time it runs (``LazyRunner``), so a
front end that only lists the methods, ``mocapfill --help`` among them, starts without them.
``auto`` reads the table too (auto/registered.py); the table knows nothing of ``auto``'s code.
"""

from __future__ import annotations

import importlib
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mocapfill_gui.engine.fill_meta import Family

if TYPE_CHECKING:
    from mocapfill_gui.engine.api import FillOutcome, MethodRunner


class LazyRunner:
    """A method's ``run``, imported from ``module`` (as ``name``) the first time it is called.

    ``label_mapped``: the database is matched by label, through the user's label map
    (``label_map.with_label_map``). The same object stays the method's ``run`` for good, so
    ``auto`` can tell the registry's own methods by identity. Loaded under a lock: the window
    loads every method in the pool while a fill may load them too."""

    def __init__(self, module: str, name: str, *, label_mapped: bool = False):
        self.module, self.name, self.label_mapped = module, name, label_mapped
        self._run: MethodRunner | None = None
        self._lock = threading.Lock()

    def load(self) -> MethodRunner:
        if self._run is None:
            with self._lock:
                if self._run is None:
                    run = getattr(importlib.import_module(self.module), self.name)
                    if self.label_mapped:
                        from mocapfill_gui.engine.label_map import with_label_map

                        run = with_label_map(run)
                    self._run = run
        return self._run

    @property
    def loaded(self) -> bool:
        return self._run is not None

    def __call__(self, *args: Any, **kwargs: Any) -> list[FillOutcome]:
        return self.load()(*args, **kwargs)

    def __repr__(self) -> str:
        return f"LazyRunner({self.module}.{self.name})"


@dataclass(frozen=True)
class MethodInfo:
    name: str
    family: Family
    display: str
    help: str
    run: LazyRunner
    min_donors: int = 0  # donors the user may name; 0 = the method takes none
    max_donors: int | None = None
    uses_prior: bool = False  # k, weights and the prior database apply

    @property
    def takes_donors(self) -> bool:
        return self.min_donors > 0


_CLASSIC = "mocapfill_gui.engine.classic.fills"
BASE = [
    MethodInfo(
        "prior",
        Family.PRIOR,
        "prior (data-driven)",
        "k nearest database poses on the visible markers, then pose + motion + smoothness solved exactly",
        LazyRunner("mocapfill_gui.engine.prior.fill", "run_prior", label_mapped=True),
        uses_prior=True,
    ),
    MethodInfo(
        "rigid",
        Family.CLASSIC,
        "rigid body",
        "carried by three or more markers on the same segment, fitted at both borders",
        LazyRunner(_CLASSIC, "run_rigid"),
        min_donors=3,
    ),
    MethodInfo(
        "pattern",
        Family.CLASSIC,
        "pattern",
        "follows the shape of the best-correlated donor visible through the gap",
        LazyRunner(_CLASSIC, "run_pattern"),
        min_donors=1,
        max_donors=1,
    ),
    MethodInfo(
        "spline",
        Family.CLASSIC,
        "cubic spline",
        "cubic spline through the samples around the gap",
        LazyRunner(_CLASSIC, "run_spline"),
    ),
    MethodInfo(
        "linear",
        Family.CLASSIC,
        "linear",
        "straight line between the samples that border the gap",
        LazyRunner(_CLASSIC, "run_linear"),
    ),
]
"""The methods themselves, in the order the fill panel offers them after ``auto``, which chooses among them."""
# methods that follow the body past a gap's only border; the others would continue it flat
EXTRAPOLATING = ("prior", "rigid")

AUTO = MethodInfo(
    "auto",
    Family.AUTO,
    "auto (best per gap)",
    "hides the same pattern in visible data nearby, fills it with every method and uses the best",
    LazyRunner("mocapfill_gui.engine.auto.registered", "run_registered"),  # choosing among BASE
    uses_prior=True,
)

METHODS: dict[str, MethodInfo] = {m.name: m for m in [AUTO, *BASE]}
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


def load_all() -> None:
    """Import every method's code now (at once, after the first time).

    A fill runs with BLAS held to one thread (engine/threads.py), and threadpoolctl's limit
    holds only for the libraries loaded when it is set: scipy's own OpenBLAS, which the methods
    bring, must be loaded by then, or its sums run on every core and fills change in their last
    bits (measured: one of 342 recorded fills, tests/record_fills.py)."""
    for m in METHODS.values():
        m.run.load()


def all_loaded() -> bool:
    """Whether every method's code is imported (``load_all`` has nothing left to do)."""
    return all(m.run.loaded for m in METHODS.values())
