"""What a fill says about itself, typed: which method made it and what that method recorded.

Every layer reads these instead of parsing strings and looking keys up in dicts:

- ``MethodRef``: the method asked for, the one that made the fill (auto's choice), its family
  and a blend's members with their weights. Its ``name`` ("auto:prior", "rigid") is the one
  place the name the technician and the reports read is made.
- one frozen record per method of what it measured and chose (``LinearParams`` ...
  ``PriorParams``; ``FillParams`` is any of them), with the enums its choices are (who chose
  the donors, which neighbour search the prior used);
- ``AutoChoice``: auto's scores per candidate method and, as ``Skip`` with a ``SkipReason``,
  why a method was not tested or filled untested (code tests the reason, people read the words).

The review layer keeps what it adds (the request that made a candidate) beside these, never in
them; the autosave's format for them is review/fill_record.py.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum
from typing import ClassVar

AUTO = "auto"  # the method that chooses among the others
BLEND = "average"  # what auto calls a blend of its candidates' fills (auto/average.py)


class Family(StrEnum):
    CLASSIC = "classic"  # from the take alone: interpolation and donor markers
    PRIOR = "prior"  # data-driven, from a database of poses (and the take's own frames)
    AUTO = "auto"  # chooses among the others per gap group (and makes their blends)


@dataclass(frozen=True)
class BlendMember:
    method: str
    weight: float  # its share of the blend, rounded to 3 decimals (the weights sum to 1)


@dataclass(frozen=True)
class MethodRef:
    """Which method made a fill.

    ``asked`` is the method the fill was asked of ("auto"), ``chosen`` the one whose fill it is
    ("prior"; ``BLEND`` for auto's blend of several, listed in ``members``). ``family`` is the
    chosen method's (``Family.AUTO`` for a blend); None only for a method this version does not
    know (an autosave of a newer one).
    """

    asked: str
    chosen: str
    family: Family | None
    members: tuple[BlendMember, ...] = ()

    @classmethod
    def of(cls, method: str, family: Family) -> MethodRef:
        """A fill made by ``method`` as asked."""
        return cls(method, method, family)

    @classmethod
    def blend(cls, members: tuple[BlendMember, ...]) -> MethodRef:
        """Auto's blend of ``members``' fills."""
        return cls(AUTO, BLEND, Family.AUTO, members)

    def chosen_by(self, asked: str) -> MethodRef:
        """This fill as the choice of ``asked`` (auto)."""
        return replace(self, asked=asked)

    @property
    def name(self) -> str:
        """As the technician, the fill report and the autosave read it: "auto:prior", "rigid"."""
        return self.chosen if self.asked == self.chosen else f"{self.asked}:{self.chosen}"

    @property
    def by_auto(self) -> bool:
        return self.asked == AUTO

    def weights(self) -> dict[str, float]:
        """A blend's members by method (empty for a single method's fill)."""
        return {m.method: m.weight for m in self.members}

    def __str__(self) -> str:
        return self.name


# -- what each method records ------------------------------------------------------------------


class DonorChoice(StrEnum):
    """Who chose the donors a pattern or rigid fill follows. Values are what the autosave stores."""

    USER = "user"  # the technician named them
    HINT = "hint"  # auto's tests: the donors its fill of the real gap chose
    AUTO = "auto"  # the donor search


class Search(StrEnum):
    """Which neighbour search found a prior fill's poses. Values are what the autosave stores."""

    UNIT = "unit index"  # an index on the markers visible throughout the gaps' solve unit
    OWN = "index on the markers seen through the gap"  # one per gap: a prior of partial poses
    SHARED = "shared all-marker index"  # the one index the short gaps share


@dataclass(frozen=True)
class HoldOut:
    """A classic fill's estimate measured on visible stretches hidden near the gap (classic/quality.py)."""

    tests: int  # stretches filled
    test_frames: int  # their length (shorter than the gap where none as long could be hidden)
    uncalibrated: float  # the estimate before calibration, beside auto's raw test errors


@dataclass(frozen=True)
class LinearParams:
    METHOD: ClassVar[str] = "linear"
    FAMILY: ClassVar[Family] = Family.CLASSIC
    before: int  # the visible frames the line joins
    after: int
    holdout: HoldOut | None = None  # None: not estimated

    @property
    def uncalibrated(self) -> float | None:
        return self.holdout.uncalibrated if self.holdout is not None else None


@dataclass(frozen=True)
class SplineParams:
    METHOD: ClassVar[str] = "spline"
    FAMILY: ClassVar[Family] = Family.CLASSIC
    support_before: int  # visible frames the spline passes through on each side
    support_after: int
    spline_support: int  # as many as were wanted
    holdout: HoldOut | None = None

    @property
    def uncalibrated(self) -> float | None:
        return self.holdout.uncalibrated if self.holdout is not None else None


@dataclass(frozen=True)
class PatternParams:
    METHOD: ClassVar[str] = "pattern"
    FAMILY: ClassVar[Family] = Family.CLASSIC
    donor_chosen_by: DonorChoice
    one_sided: bool  # the gap has one visible border: a constant offset is carried
    holdout: HoldOut | None = None

    @property
    def uncalibrated(self) -> float | None:
        return self.holdout.uncalibrated if self.holdout is not None else None


@dataclass(frozen=True)
class RigidParams:
    METHOD: ClassVar[str] = "rigid"
    FAMILY: ClassVar[Family] = Family.CLASSIC
    donor_chosen_by: DonorChoice
    fit_frames: int  # visible frames next to the gap where the marker and its donors were fitted
    offset_drift: float  # change of the carried offset from one border to the other, take's units
    sides: tuple[str, ...]  # borders it was carried from ("after", "before")
    fit_scatter: float  # RMS scatter of the marker in the donors' rigid frame, take's units
    uncalibrated: float  # the estimate before calibration (classic/quality.py: rigid_uncalibrated)
    donor_sets: tuple[tuple[str, ...], ...] = ()  # several sets averaged (empty: one)
    set_weights: tuple[float, ...] = ()


@dataclass(frozen=True)
class PriorHoldOut:
    """A prior fill's estimate measured on its gaps' pattern hidden nearby (prior/holdout.py)."""

    error: float  # RMS error of the test fills, take's units
    frames: float  # frames per test
    tests: int


@dataclass(frozen=True)
class PriorPart:
    """How a prior fill's body part was searched besides the whole pose (prior/parts.py)."""

    features: tuple[str, ...]  # the visible markers it was searched on
    seen_from: tuple[str, ...]  # the anchor markers of the frame they were seen from (empty: the pelvis)
    weight: float  # its share of the pose target; the whole-pose search has the rest
    test_error: float  # mm, its error on the take's own frames (the test that chose it)
    whole_test_error: float  # mm, the whole-pose search's on the same test


@dataclass(frozen=True)
class PriorParams:
    """The settings a prior fill ran with and how it found its poses. ``w_skeleton``, ``search``
    and ``quality_spread`` are None for a fill an older version saved without them."""

    METHOD: ClassVar[str] = "prior"
    FAMILY: ClassVar[Family] = Family.PRIOR
    k: int
    w_pose: float
    w_motion: float
    w_smooth: float
    w_skeleton: float | None
    self_prior: bool
    database: str  # the database's name
    database_frames: int
    search: Search | None = None
    quality_spread: float | None = None  # the neighbours' spread estimate, take's units
    two_borders: bool = True  # a one-sided gap keeps the spread's estimate (no hold-out)
    holdout: PriorHoldOut | None = None
    part: PriorPart | None = None  # None: the whole-pose search alone

    @property
    def uncalibrated(self) -> None:
        return None  # auto weighs the prior's own (calibrated) estimate


FillParams = LinearParams | SplineParams | PatternParams | RigidParams | PriorParams
PARAMS: dict[str, type[FillParams]] = {
    c.METHOD: c for c in (LinearParams, SplineParams, PatternParams, RigidParams, PriorParams)
}
"""Each method's record, by method name."""


def family_of(method: str) -> Family | None:
    """The family of a method that makes fills (None: one this version does not know)."""
    if method in (AUTO, BLEND):
        return Family.AUTO
    kind = PARAMS.get(method)
    return kind.FAMILY if kind is not None else None


# -- what auto records ----------------------------------------------------------------------------


class SkipReason(StrEnum):
    """Why auto did not test a costly method on a group. Values are what the autosave stores."""

    CANNOT_FILL = "cannot fill"  # it cannot fill the real gap
    ONLY_METHOD = "only method"  # nothing else can: it fills the group untested
    NO_CHANCE = "no chance"  # its own estimate leaves it no chance against the best classic fill
    FAILED = "failed"  # it failed on the whole take (an error, e.g. a prior that cannot serve it)


# the words of the two reasons that say nothing more (the third gives the estimates it compared)
CANNOT_FILL_WORDS = "cannot fill the real gap"
ONLY_METHOD_WORDS = "the only method that can fill this gap"
FAILED_WORDS = "failed"  # a method's failure reads "<method> failed: <why>" (``SkipReason.FAILED``)


@dataclass(frozen=True)
class Skip:
    method: str
    reason: SkipReason
    words: str  # as the quality basis says it ("not tested: its own estimate 14.5 leaves it no chance ...")

    @property
    def forced(self) -> bool:
        """The method fills the group untested, as the only one that can."""
        return self.reason is SkipReason.ONLY_METHOD


@dataclass(frozen=True)
class MethodScore:
    """One candidate method's figures for the group, in the take's units, rounded to 0.01
    (None: not finite, e.g. it failed a test or could not fill)."""

    method: str
    score: float | None  # what auto ranked: the mean of the test rounds and the own estimate
    own: float | None  # the method's own estimate
    tests: tuple[float | None, ...]  # its RMS error in each test round


@dataclass(frozen=True)
class AutoChoice:
    """What auto measured for the group a fill belongs to, and why a method was left out."""

    scores: tuple[MethodScore, ...]  # every candidate (and a blend), in the order auto tried them
    group_quality: float | None  # the chosen method's score for the whole group
    not_tested: tuple[Skip, ...] = ()

    def of(self, method: str) -> MethodScore | None:
        return next((s for s in self.scores if s.method == method), None)
