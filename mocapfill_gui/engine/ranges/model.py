"""The calibration table: per method and level, a centre and the residual quantiles around it.

A fill's error is stated as a ratio to evidence it has: the log of its true error is
predicted from its own estimate, its local tests and the motion at its borders
(``subjects.FEATURES``, a least-squares line per method, level and range of gap lengths:
``Cell``), and the interval is that centre moved by the 10th and 90th percentiles of the
residuals the same prediction made on gaps of other actors in the same cell: split-conformal
prediction, one calibration set per cell ("Mondrian"), so the stated share holds per method
and gap length and not only on average. A member of a group is
predicted from its group's centre, moved by what its own estimate and motion say.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.engine.ranges.error_range import COVERAGE
from mocapfill_gui.engine.ranges.subjects import FEATURES, Subject, test_spread, vector

FORMAT, VERSION = "mocapfill-calibration", 1


class TableError(MocapfillError):
    """A calibration table that cannot be read (``path``, ``problem``)."""


@dataclass(frozen=True)
class Cell:
    """Gaps up to ``max_seconds`` long: the centre's line (``features``, ``coef`` with the
    intercept first) and the quantiles of ``n`` scores it left on other actors' gaps: ``mid``
    the median, ``low``/``high`` the interval's ends. A score is the residual (log true - log
    centre) over the fill's scale (``scale``): with ``floor`` set, the spread of its own local
    tests (their log standard deviation, ``typical`` where it has fewer than two) with the floor
    added in quadrature, so a fill whose tests agree gets a narrower range than one whose tests
    scatter; without, 1."""

    max_seconds: float
    n: int
    features: tuple[str, ...]
    coef: tuple[float, ...]
    low: float
    mid: float
    high: float
    floor: float | None = None
    typical: float = 0.0
    base: str = "estimate"  # what the line moves: the fill's own estimate, or (a member) its group's centre

    def scale(self, s: Subject) -> float:
        if self.floor is None:
            return 1.0
        spread = test_spread(s) if len(s.tests) >= 2 else self.typical
        return math.hypot(self.floor, spread)

    def as_dict(self) -> dict:
        return {
            "max_seconds": None if math.isinf(self.max_seconds) else self.max_seconds,
            "n": self.n,
            "features": list(self.features),
            "coef": [round(c, 6) for c in self.coef],
            "low": round(self.low, 6),
            "mid": round(self.mid, 6),
            "high": round(self.high, 6),
            "floor": None if self.floor is None else round(self.floor, 6),
            "typical": round(self.typical, 6),
            "base": self.base,
        }


@dataclass(frozen=True)
class Model:
    method: str
    level: str
    cells: tuple[Cell, ...]  # by growing max_seconds; the last holds any longer gap

    def cell(self, seconds: float) -> Cell:
        for c in self.cells:
            if seconds <= c.max_seconds:
                return c
        return self.cells[-1]

    def centre_log(self, s: Subject, group_log: float | None = None) -> float:
        """Log of the centre before the cell's median (a member's offset is its group's centre)."""
        return line(self.cell(s.seconds), s, group_log)

    def as_dict(self) -> dict:
        return {"method": self.method, "level": self.level, "cells": [c.as_dict() for c in self.cells]}


def line(cell: Cell, s: Subject, group_log: float | None = None) -> float:
    """``cell``'s line at ``s``: the log of its estimate (or its group's centre, for a cell whose
    base says so) moved by the intercept and the features."""
    if cell.base == "group":
        if group_log is None:
            raise ValueError("a member's centre needs its group's")
        base = group_log
    else:
        base = math.log(max(s.estimate, 1e-12))
    return float(base + cell.coef[0] + vector(s, cell.features) @ np.asarray(cell.coef[1:]))


@dataclass(frozen=True)
class Table:
    models: Mapping[tuple[str, str], Model]
    coverage: float = COVERAGE
    learned_from: Mapping = field(default_factory=dict)
    source: str = ""  # the file it was read from ("" for one just learned)

    def model(self, method: str, level: str) -> Model | None:
        return self.models.get((method, level))

    def as_dict(self) -> dict:
        return {
            "format": FORMAT,
            "version": VERSION,
            "coverage": self.coverage,
            "learned_from": dict(self.learned_from),
            "models": [m.as_dict() for m in self.models.values()],
        }

    def save(self, path: str | Path) -> None:
        from mocapfill_gui.core.files import atomic_write

        atomic_write(Path(path), (json.dumps(self.as_dict(), indent=1) + "\n").encode("utf-8"))


def _cell(c: Mapping) -> Cell:
    feats = tuple(str(f) for f in c["features"])
    unknown = [f for f in feats if f not in FEATURES]
    if unknown:
        raise ValueError(f"unknown feature(s) {', '.join(unknown)}")
    coef = tuple(float(v) for v in c["coef"])
    if len(coef) != len(feats) + 1:
        raise ValueError("as many coefficients as features plus one are needed")
    top = math.inf if c["max_seconds"] is None else float(c["max_seconds"])
    floor = None if c.get("floor") is None else float(c["floor"])
    typical = float(c.get("typical", 0.0))
    base = str(c.get("base", "estimate"))
    if base not in ("estimate", "group"):
        raise ValueError(f"a cell's base is {base!r}")
    cell = Cell(top, int(c["n"]), feats, coef, float(c["low"]), float(c["mid"]), float(c["high"]), floor, typical, base)
    if not cell.low <= cell.mid <= cell.high or cell.n < 1 or not all(map(math.isfinite, coef)):
        raise ValueError("a cell's quantiles are out of order")
    return cell


def _model(d: Mapping) -> Model:
    cells = tuple(_cell(c) for c in d["cells"])
    if not cells:
        raise ValueError("a model without cells")
    return Model(str(d["method"]), str(d["level"]), cells)


def read_table(path: str | Path) -> Table:
    """A table written by ``Table.save`` (``mocapfill calibrate``); ``TableError`` if it is not one."""
    p = Path(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise TableError(p, f"not a readable calibration table ({e})") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise TableError(p, "not a mocapfill calibration table")
    if d.get("version") != VERSION:
        raise TableError(p, f"calibration table version {d.get('version')} (this mocapfill reads {VERSION})")
    try:
        models = [_model(m) for m in d["models"]]
        coverage = float(d.get("coverage", COVERAGE))
    except (KeyError, TypeError, ValueError) as e:
        raise TableError(p, f"the calibration table is damaged ({e})") from None
    return Table({(m.method, m.level): m for m in models}, coverage, d.get("learned_from") or {}, str(p))


SHIPPED = Path(__file__).with_name("calibration.json")
_shipped: Table | None = None


def shipped_table() -> Table | None:
    """The table that comes with mocapfill (learned from the shared takes), or None without one."""
    global _shipped
    if _shipped is None and SHIPPED.is_file():
        _shipped = read_table(SHIPPED)
    return _shipped


def quantile_pair(residuals: Sequence[float], coverage: float) -> tuple[float, float, float]:
    """(low, median, high) of split-conformal residuals: the order statistics that hold
    ``coverage`` of a new draw between them, with the finite-sample correction ((n + 1) ranks)."""
    r = np.sort(np.asarray(residuals, float))
    n = r.size
    tail = (1 - coverage) / 2
    lo_rank = max(int(math.floor(tail * (n + 1))), 1)
    hi_rank = min(int(math.ceil((1 - tail) * (n + 1))), n)
    return float(r[lo_rank - 1]), float(np.median(r)), float(r[hi_rank - 1])
