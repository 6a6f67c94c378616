"""Evidence for a calibration table: gaps cut into clean takes, filled, and their true errors.

Each case hides a known stretch (``evaluation.Cut``), fills it with one method and keeps, per
filled gap, what the fill knew (``features.FillFacts``) beside the error it really made. A
record names its actor, so a table can be learned leave-one-actor-out: the fills of an actor
are judged only by what was learned from the others.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.engine.api import Cancel, FillContext, FillOptions, GapFill, Progress
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.evaluation import Cut
from mocapfill_gui.engine.ranges.features import FillFacts, Motion, describe, groups_of


def study_figures(o: GapFill) -> dict:
    """The fill's own figures behind its estimate, kept with a record for study (not used by a table)."""
    p = o.params
    out: dict = {}
    for name in ("quality_spread", "fit_scatter", "offset_drift", "uncalibrated", "two_borders"):
        v = getattr(p, name, None)
        if isinstance(v, (bool, int, float)):
            out[name] = v
    holdout = getattr(p, "holdout", None)
    if holdout is not None and hasattr(holdout, "error"):
        out["quality_holdout"] = holdout.error
    if o.auto is not None:
        out["scores"] = {s.method: s.score for s in o.auto.scores}
        out["own_estimates"] = {s.method: s.own for s in o.auto.scores}
        out["group_quality"] = o.auto.group_quality
    return out


@dataclass(frozen=True)
class Record:
    """One filled gap of a calibration case, with its true RMS error (the take's units)."""

    facts: FillFacts
    true: float
    actor: str  # whose take (the fold it belongs to)
    row: str  # the kind of case ("one marker 1 s", "scattered", ...)
    case: str  # names the case; the gaps of one group share it and ``group``
    group: str  # names the gap's group within the case
    marker: str  # the marker's label
    frames: int
    start: int = 0  # the gap's first frame
    extra: dict = field(default_factory=dict)  # the fill's own figures behind its estimate, for study

    def as_dict(self) -> dict:
        return {**self.__dict__, "facts": self.facts.as_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> Record:
        return cls(**{**d, "facts": FillFacts.from_dict(d["facts"])})


@dataclass(frozen=True)
class Case:
    """A cut to fill: its actor, the row it stands for and the prior takes it may use."""

    cut: Cut
    actor: str
    row: str
    name: str
    prior: tuple[str, ...] = ()


def true_error(o: GapFill, truth: np.ndarray) -> float:
    d = o.values - truth[o.gap.start : o.gap.stop, o.gap.marker]
    return float(np.sqrt((d**2).sum(axis=1).mean()))


def records_of(case: Case, options: FillOptions, progress: Progress | None = None, cancel: Cancel | None = None):
    """The records of one case filled with ``options`` (its method, its k and weights)."""
    ctx: FillContext = case.cut.ctx
    outs = fill_gaps(ctx, case.cut.gaps, options, progress, cancel)
    groups = groups_of(case.cut.gaps, ctx.subjects)
    facts = describe(outs, ctx, groups, Motion(ctx.positions, ctx.rate))
    gid = {g: f"{m[0].marker}:{m[0].start}" for g, m in groups.items()}
    out = []
    for o in outs:
        if isinstance(o, GapFill) and o.gap in facts:
            out.append(
                Record(
                    facts[o.gap],
                    true_error(o, case.cut.truth),
                    case.actor,
                    case.row,
                    case.name,
                    gid[o.gap],
                    ctx.labels[o.gap.marker],
                    o.gap.frames,
                    o.gap.start,
                    study_figures(o),
                )
            )
    return out


class RecordFile:
    """Records as JSON lines, appended as they are measured, so a long collection that is
    stopped keeps what it has and resumes: a (case, method, setting) marked done is not refilled."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.records: list[tuple[Record, str]] = []
        self.done: set[tuple[str, str, str]] = set()
        if self.path.exists():
            self._read()

    def _read(self) -> None:
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as e:
            raise MocapfillError(self.path, f"the records cannot be read ({e})") from None
        for i, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
                if "done" in d:
                    self.done.add(tuple(d["done"]))
                else:
                    setting = d.pop("setting", "")
                    self.records.append((Record.from_dict(d), setting))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                if i == len(lines):  # the last line of a run that was killed while writing it
                    continue
                raise MocapfillError(self.path, f"line {i} is not a calibration record") from None

    def add(self, case: Case, method: str, setting: str, got: list[Record]) -> None:
        with self.path.open("a", encoding="utf-8") as f:
            for r in got:
                f.write(json.dumps({**r.as_dict(), "setting": setting}) + "\n")
            f.write(json.dumps({"done": [case.name, method, setting]}) + "\n")
        self.records += [(r, setting) for r in got]
        self.done.add((case.name, method, setting))
