"""The engine's front door: what a fill request carries in, and what every method gives back.

A request is a ``FillContext`` (the take as the engine sees it, units resolved once) plus
``FillOptions`` (typed, documented fields; tuning knobs nested per family). A method that
cannot fill a gap says so (``Unfillable`` with a reason) instead of returning garbage; the
review session and the CLI show that reason to the technician.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.clusters import RootError, find_root_cluster
from mocapfill_gui.engine.fill_meta import AutoChoice, FillParams, MethodRef
from mocapfill_gui.engine.ranges.error_range import FillRange

if TYPE_CHECKING:  # only for annotations: the engine never needs the file behind a take
    from mocapfill_gui.core.take import Take

Progress = Callable[[float, str], None]
"""progress(fraction in [0, 1], short message)."""

Cancel = Callable[[], bool]
"""cancel() -> True once the caller wants the fill stopped."""

Units = Literal["mm", "cm", "m"]
UNIT_SCALE: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0}  # -> millimetres


class FillError(MocapfillError):
    """This method cannot fill this gap; the message says why, in the technician's terms."""

    def __init__(self, problem: str, path: str | Path | None = None):
        super().__init__(path, problem)


class Cancelled(Exception):
    """The caller asked the fill to stop; nothing partial is returned."""


# -- outcomes ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PoseBlock:
    """The neighbour poses of one solve, shared by the traces of every gap solved in it.

    The gaps of a body part are solved together and rest on the same k poses per frame; each
    gap's trace is a window on this block, so the poses are held, and autosaved, once per
    solve rather than once per marker (14 copies of 4-6 MB for a both-arms dropout).
    """

    start: int  # take frame of row 0
    poses: np.ndarray  # (n, k, M, 3) float32, placed in the take's coordinates
    key: str = field(default_factory=lambda: uuid.uuid4().hex[:16])  # names it in the autosave

    @property
    def stop(self) -> int:
        return self.start + int(self.poses.shape[0])


class LazyPoses(Protocol):
    """A solve's pose block made (or read) each time it is called, never kept: a window holding
    every fill's poses held 16 KB per filled frame (gigabytes on a 120k-frame take), so the
    view makes those of the gap on screen when it shows them. ``key`` names the block as the
    autosave stores it (the same each call)."""

    @property
    def key(self) -> str: ...

    def __call__(self) -> PoseBlock: ...


@dataclass(frozen=True)
class NeighbourTrace:
    """Which database poses produced each filled frame, so the GUI can show them.

    Rows are the frames ``start .. start + len(weight)`` of the take. ``poses`` is a view on
    ``block`` (made on construction when not given), shared with the traces of the other
    gaps of the same solve.
    """

    start: int
    sources: list[str]
    take_index: np.ndarray  # (n, k) int32, index into ``sources``
    frame: np.ndarray  # (n, k) int32, frame within that source take
    weight: np.ndarray  # (n, k) float32, kernel-regression weights (rows sum to 1)
    poses: np.ndarray | None = None  # (n, k, M, 3) float32, placed in the take's coordinates
    block: PoseBlock | None = None
    # the poses left for later (``FillOptions.pose_later``): makes this solve's block when called
    posing: LazyPoses | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:  # the one completion of a frozen trace, at construction
        if self.block is None and self.poses is not None:
            object.__setattr__(self, "block", PoseBlock(self.start, self.poses))
        elif self.block is not None and self.poses is None:
            a = self.start - self.block.start
            object.__setattr__(self, "poses", self.block.poses[a : a + len(self.weight)])

    def rows(self, a: int, b: int) -> NeighbourTrace:
        """Rows ``a:b`` (frames ``start + a`` ..), sharing this trace's pose block."""
        return NeighbourTrace(
            self.start + a,
            self.sources,
            self.take_index[a:b],
            self.frame[a:b],
            self.weight[a:b],
            self.poses[a:b] if self.poses is not None else None,
            self.block,
            self.posing,
        )

    @property
    def block_key(self) -> str | None:
        """The key of the pose block this trace is a window on, made or still to make."""
        return self.block.key if self.block is not None else self.posing.key if self.posing is not None else None

    def posed(self, made: dict[str, PoseBlock] | None = None) -> NeighbourTrace:
        """This trace with its neighbour poses, made now if they were left for later (the trace
        returned holds them; this one stays without). ``made``: blocks already made, by key (a
        solve's traces share one): a block found there is not made again, one made goes there."""
        if self.poses is not None or self.posing is None:
            return self
        if made is None:
            return replace(self, poses=None, block=self.posing(), posing=None)
        key = self.posing.key
        if key not in made:
            made[key] = self.posing()
        return replace(self, poses=None, block=made[key], posing=None)


EVIDENCE_MAX_TESTS = 8  # local tests kept per fill: auto runs at most 4 rounds, classic hold-outs 6


@dataclass(frozen=True)
class LocalTest:
    """One hidden-stretch test behind a fill: its marker hidden over frames ``start:stop`` of
    visible data near the gap and filled the same way. The real samples there are in the take,
    so a reviewer can see how wrong the method was on known truth."""

    start: int
    stop: int
    values: np.ndarray  # (stop - start, 3) float32, the test fill in the take's units
    error: float  # RMS error of the fill (as computed, before float32) against the real samples, take's units
    where: str = ""  # which placement, in words ("round 1: before the gap")


@dataclass(frozen=True)
class Evidence:
    """The local tests of the method that made a fill (auto's rounds, a classic fill's hold-outs).

    ``tests`` is empty when the method was not tested here; ``note`` then says why (a method
    whose estimate is not a hold-out, no visible stretch to hide, a method auto did not test)."""

    method: str  # whose fills ``tests`` holds ("pattern", "average of prior 0.52, rigid 0.48")
    tests: tuple[LocalTest, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class GapFill:
    """A candidate fill for one gap: the engine's word on it, which no other layer changes
    (the review keeps what it adds, the request that made it, beside it)."""

    gap: Gap
    values: np.ndarray  # (gap.frames, 3) in the take's units
    ref: MethodRef  # which method made it (auto's choice, a blend's members)
    params: FillParams | None = None  # what that method measured and chose (None: not known)
    donors: tuple[str, ...] = ()
    quality: float | None = None  # estimated RMS error in the take's units; lower is better
    quality_basis: str = ""  # how ``quality`` was estimated, in words
    frame_cost: np.ndarray | None = None  # (gap.frames,) per-frame cost, where the method has one
    neighbours: NeighbourTrace | None = None
    group: str = ""  # shared by gaps that were filled together in one solve
    evidence: Evidence | None = None  # the local tests behind ``quality``, where the method ran any
    auto: AutoChoice | None = None  # auto's scores for the fill's group, when auto chose it
    subject: str = ""  # the actor whose markers the fill ran on, in a take of several
    # the error range stated for this fill (engine/ranges): set by ``dispatch.fill_gaps`` after the
    # method ran, from a calibration table; the values and ``quality`` are the method's own
    error_range: FillRange | None = None

    @property
    def method(self) -> str:
        """The method's name as the technician and the reports read it ("auto:prior")."""
        return self.ref.name


@dataclass(frozen=True)
class Unfillable:
    gap: Gap
    method: str  # the method asked for
    reason: str


FillOutcome = GapFill | Unfillable

Partial = Callable[[list[FillOutcome], list[Gap]], None]
"""partial(outcomes, settled): results available before the run ends, so a front end can show them.

``outcomes`` are the newest candidates (or refusals) for some gaps; a later call may replace a
gap's candidate with a better one. ``settled`` are gaps whose latest outcome is now final in
this run (they may or may not be among ``outcomes``). The run's return value stays the
complete answer; a caller that ignores partial results loses nothing.
"""


def no_partial(outcomes: list[FillOutcome], settled: list[Gap]) -> None:
    pass


class MethodRunner(Protocol):
    """run(ctx, gaps, options, progress, cancel, partial) -> one outcome per gap, in order."""

    def __call__(
        self,
        ctx: FillContext,
        gaps: list[Gap],
        options: FillOptions,
        progress: Progress,
        cancel: Cancel,
        partial: Partial | None = None,
    ) -> list[FillOutcome]: ...


def scaled(progress: Progress, lo: float, hi: float, prefix: str = "") -> Progress:
    """A progress callback for a sub-task that reports into [lo, hi] of ``progress``, its
    message prefixed (e.g. "testing prior near the gaps: "), so nested stages stay honest."""

    def report(fraction: float, message: str) -> None:
        f = min(max(float(fraction), 0.0), 1.0)
        progress(lo + (hi - lo) * f, f"{prefix}{message}" if message else prefix.rstrip(": "))

    return report


# -- the take as the engine sees it ------------------------------------------------------------


def guess_units(positions: np.ndarray, labels: Sequence[str]) -> Units:
    """Length unit of a take whose file does not say, from the size of its root cluster.

    A pelvis (or any rigid cluster found on a person) spans ~250 mm, 25 cm or 0.25 m.
    """
    try:
        cluster = find_root_cluster(positions, list(labels))
    except RootError:
        return "mm"
    idx = [list(labels).index(c) for c in cluster]
    d = np.linalg.norm(positions[:, idx[0]] - positions[:, idx[1]], axis=1)
    d = d[np.isfinite(d)]
    if not d.size:
        return "mm"
    med = float(np.median(d))
    return "m" if med < 2.0 else "cm" if med < 60.0 else "mm"


@dataclass
class FillContext:
    """The take as the engine sees it: no file handling, no Qt, units always known.

    ``units`` is the file's own ``POINT:UNITS`` when it names mm, cm or m; otherwise it was
    guessed from the body's size, and ``units_guessed`` says so.
    """

    positions: np.ndarray  # (frames, markers, 3) float64, NaN where missing
    labels: list[str]  # canonical labels (after the last ':'): what databases and donors match on
    rate: float
    name: str = ""
    source_path: str = ""
    units: Units = "mm"
    units_guessed: bool = False
    subjects: tuple[str, ...] = ()  # per marker, the actor it belongs to ("" none); () = one actor
    names: tuple[str, ...] = ()  # per marker, how the technician knows it ("Ben:LWRA"); () = labels
    first_frame: int = 0  # the file's number of frame index 0, for messages

    @classmethod
    def from_take(cls, take: Take) -> FillContext:
        positions, labels = take.positions, list(take.canonical)
        if take.units in UNIT_SCALE:
            units, guessed = take.units, False
        else:
            units, guessed = guess_units(positions, labels), True
        return cls(
            positions,
            labels,
            float(take.rate),
            take.name,
            str(take.path),
            units,  # type: ignore[arg-type]
            guessed,
            tuple(take.subject_of),
            tuple(take.display_labels),
            int(take.first_frame),
        )

    def __post_init__(self) -> None:
        n = self.positions.shape[1] if self.positions.ndim == 3 else len(self.labels)
        for what, seq in (("labels", self.labels), ("subjects", self.subjects), ("names", self.names)):
            if seq and len(seq) != n:
                raise ValueError(f"FillContext: {len(seq)} {what} for {n} markers")

    def select(self, markers: Sequence[int]) -> FillContext:
        """The context of ``markers`` only (every per-marker field follows)."""
        idx = [int(m) for m in markers]
        return replace(
            self,
            positions=self.positions[:, idx],
            labels=[self.labels[i] for i in idx],
            subjects=tuple(self.subjects[i] for i in idx) if self.subjects else (),
            names=tuple(self.names[i] for i in idx) if self.names else (),
        )

    def subject_of(self, marker: int) -> str:
        return self.subjects[marker] if self.subjects else ""

    @property
    def subject_names(self) -> list[str]:
        """Distinct subjects in marker order; one entry ("") for a take without subjects."""
        return list(dict.fromkeys(self.subjects)) if self.subjects else [""]

    def name_of(self, marker: int) -> str:
        return self.names[marker] if self.names else self.labels[marker]

    def frames_text(self, start: int, stop: int) -> str:
        """Frames ``start:stop`` (0-based, stop exclusive) as a person reads them: first..last, file numbers."""
        return f"{self.first_frame + start}..{self.first_frame + stop - 1}"

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_markers(self) -> int:
        return int(self.positions.shape[1])

    @property
    def to_mm(self) -> float:
        return UNIT_SCALE[self.units]

    def index(self, label: str) -> int:
        try:
            return self.labels.index(label)
        except ValueError:
            raise FillError(f"no marker named {label!r} in this take") from None


# -- options -----------------------------------------------------------------------------------


class LoadedPrior(Protocol):
    """A prior database held in memory (``prior.database.PriorDatabase``; the front door does not
    import the prior family), as the layers above the engine name it."""

    @property
    def name(self) -> str: ...

    @property
    def n_frames(self) -> int: ...

    @property
    def labels(self) -> list[str]: ...


PriorSource = str | Path | Sequence[str | Path] | LoadedPrior | None
"""Where prior poses come from: None (the take's own frames only), a loaded database, or paths
of saved databases, C3D files and folders of them."""


@dataclass(frozen=True)
class ClassicTuning:
    """Knobs of the classic fills; defaults measured on the real takes (engine/classic)."""

    spline_support: int = 8  # visible frames of support wanted on each side of a spline fill
    rigid_donors: int = 3  # markers carrying a rigid-body fill when the user names none
    # ... in this many of the best sets, their fills averaged by 1 / scatter^2 (classic/fills.py)
    rigid_sets: int = 3
    # (marker index, donor labels) tried before the donor search when they serve the gap: auto's
    # tests use the donors its fill of the real gap chose (pattern: the first one)
    hints: tuple[tuple[int, tuple[str, ...]], ...] = ()


@dataclass(frozen=True)
class PriorTuning:
    """Knobs of the prior fill that benchmarks vary; defaults are the measured ones.

    ``window_s`` (extra frames a candidate must match too), ``confidence`` (neighbour
    disagreement lowers the pose weight) and ``align="none"`` were measured and are off.
    """

    pca_dims: int = 16  # dimensions of the kd-tree's PCA projection
    tau: float = 0.05  # s; velocity features are tau * velocity, beside the positions
    align: Literal["rigid", "translate", "none"] = "rigid"  # neighbours moved onto the anchors
    anchors: int = 4  # visible markers each neighbour is aligned on
    window_s: tuple[float, ...] = ()
    bandwidth: float = 1.0  # kernel bandwidth, relative to the nearest neighbour's distance
    offset: bool = True  # correct the actor's marker-placement offset at the borders
    offset_frames: int = 12  # frames each side of a gap used to measure that offset
    taper_frames: float = 30.0  # the pose weight ramps up over this many frames from a border
    confidence: float = 0.0  # mm; 0 = off
    index_budget_rows: int = 750_000  # tree rows built per fill for unit-specific indexes
    # measure the quality estimate on the gaps' pattern hidden nearby (prior/holdout.py): one more run
    holdout: bool = True
    # a hidden body part (two markers or more) also searched on its own nearby markers, used where a
    # test on the fill's database finds it better than the whole pose by more than chance (prior/parts.py)
    parts: bool = True


@dataclass(frozen=True)
class AutoTuning:
    """Which methods ``auto`` tries and how many local test placements it uses."""

    candidates: tuple[str, ...] = ("prior", "rigid", "pattern", "spline", "linear")
    rounds: int = 4
    # the prior is tested only where its own estimate x (rounds x floor + 1) / (rounds + 1)
    # is below the best classic score: its test errors are rarely below floor x its estimate
    prior_floor: float = 0.5
    # blend the candidates within auto/average.py's WITHIN x the best score where the blend tests better
    average: bool = True


@dataclass(frozen=True)
class FillOptions:
    """One fill request's parameters; defaults are the benchmarked ones.

    The flat fields are what the CLI and the fill panel expose; per-family tuning is nested.
    """

    method: str = "auto"
    donors: tuple[str, ...] | None = None  # user-chosen donor labels (pattern: 1, rigid: >= 3)
    max_gap_s: float | None = None  # leave longer gaps unfilled
    max_gap_frames: int | None = None  # leave gaps of more frames unfilled (beside or instead of max_gap_s)
    # data-driven prior fill (also used by auto when it tries the prior)
    k: int = 32  # neighbour poses per frame
    w_pose: float = 1.0
    w_motion: float = 30.0
    w_smooth: float = 1000.0
    w_skeleton: float = 10.0  # distances to the markers of the own and adjacent segments (prior/distances.py)
    self_prior: bool = True  # let the take's own frames (partial ones too) join the prior
    prior: PriorSource = None
    label_map: tuple[tuple[str, str], ...] = ()  # (take label, database label) where the names differ
    classic: ClassicTuning = field(default_factory=ClassicTuning)
    prior_tuning: PriorTuning = field(default_factory=PriorTuning)
    auto: AutoTuning = field(default_factory=AutoTuning)
    # only the values are wanted (auto's hidden-stretch tests): methods may skip their quality
    # estimate and the neighbour poses kept for display
    values_only: bool = False
    # the neighbour poses behind a prior fill, posed for the 3-D view (16 KB per filled frame at
    # k = 32 and 41 markers): a command-line fill shows none and leaves them out (a 120k-frame
    # take held gigabytes of them); which database frames were used is kept either way
    neighbour_poses: bool = True
    # with neighbour_poses: pose them only when asked (``NeighbourTrace.posed``), each time, never
    # kept. Auto asks this of the prior's fill of the real gaps and, unless asked it too (the GUI,
    # which poses the gap on screen), poses the fills it keeps: most of them lose to another
    # method, and posing every one cost more than the rest of their trace
    pose_later: bool = False
    # the calibration table the fills' error ranges are stated from (``mocapfill calibrate``):
    # None = $MOCAPFILL_CALIBRATION if set, else the table shipped with mocapfill
    calibration: str | None = None

    def described(self) -> dict[str, int | float | bool]:
        """The user-facing settings, for a fill's provenance."""
        return {
            "k": self.k,
            "w_pose": self.w_pose,
            "w_motion": self.w_motion,
            "w_smooth": self.w_smooth,
            "w_skeleton": self.w_skeleton,
            "self_prior": self.self_prior,
        }
