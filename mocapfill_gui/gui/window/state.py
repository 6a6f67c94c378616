"""What the main window shows and acts on, in one typed object with no Qt in it.

The window's parts (opening takes, the prior, fills, decisions, the review aids, the layout)
share this object instead of attributes on the window: each field has one meaning and one
type, and a part that needs another's state reads it here (napari's ``Window`` over its
Qt-free viewer model, glue's session). Widgets hold their own display state; nothing here
is a widget.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mocapfill_gui.core.edits import SampleEdit
from mocapfill_gui.core.gaps import Gap, missing_mask
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import FillContext, edits_of
from mocapfill_gui.gui.view3d.view import ACCEPTED_FILL, CANDIDATE_FILL, NO_FILL
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, ReviewSession
from mocapfill_gui.review.store import ReviewStore

LabelMap = tuple[tuple[str, str], ...]  # take label -> database label


@dataclass
class PriorState:
    """The prior the fills use, and what is known of it."""

    paths: list[str] | None = None  # database folders or C3D takes; None: the take's own frames only
    pinned: bool = False  # given on the command line: kept for every take
    label_map: LabelMap = ()
    db_labels: list[str] = field(default_factory=list)  # the current prior database's labels, once checked
    last_tried: list[str] | None = None  # the last prior chosen (a label map may make it serve again)
    is_demo: bool = False  # the demo's own prior: never remembered


@dataclass
class TakeDisplay:
    """The take as the views draw it: positions with candidate and accepted fills put in."""

    positions: np.ndarray  # (F, M, 3)
    filled: np.ndarray  # (F, M) bool: the shown value is a fill
    fill_kind: np.ndarray  # (F, M) int8: the 3-D view's NO_FILL, CANDIDATE_FILL or ACCEPTED_FILL
    no_data: list[int]  # markers with no sample in the whole take
    missing_percent: float

    @classmethod
    def of(cls, take: Take) -> TakeDisplay:
        mask = missing_mask(take.positions)
        return cls(
            positions=take.positions.copy(),
            filled=np.zeros(take.positions.shape[:2], dtype=bool),
            fill_kind=np.zeros(take.positions.shape[:2], dtype=np.int8),
            no_data=[int(m) for m in np.flatnonzero(mask.all(axis=0))] if take.n_frames else [],
            missing_percent=float(mask.mean() * 100) if take.positions.size else 0.0,
        )

    def apply(self, session: ReviewSession, gaps: list[Gap]) -> None:
        """Candidate and accepted values in, rejected and unfilled gaps missing."""
        for g in gaps:
            e = session.entry(g)
            c, sl = e.candidate, slice(g.start, g.stop)
            if c is not None and e.state in (CANDIDATE, ACCEPTED):
                self.positions[sl, g.marker] = c.values
                self.filled[sl, g.marker] = True
            else:
                self.positions[sl, g.marker] = np.nan
                self.filled[sl, g.marker] = False
            kind = {CANDIDATE: CANDIDATE_FILL, ACCEPTED: ACCEPTED_FILL}.get(e.state, NO_FILL)
            self.fill_kind[sl, g.marker] = kind if c is not None else NO_FILL


@dataclass
class WindowState:
    """The open take and its review, the selection, and the prior in use."""

    take: Take | None = None
    session: ReviewSession | None = None
    store: ReviewStore | None = None  # None: no autosave (a take built in memory)
    demo: bool = False
    display: TakeDisplay | None = None
    selected: Gap | None = None  # the gap under review
    selection: list[Gap] = field(default_factory=list)  # what F, A and R act on: its group, or the rows picked
    prior: PriorState = field(default_factory=PriorState)
    last_cancel_s: float | None = None  # Cancel pressed to the fill stopped, for the benchmark
    finding: str | None = None  # the key of the finding under review
    show_recorded: bool = False  # its markers as the file recorded them, not fixed
    _ctx: FillContext | None = None
    _ctx_take: Take | None = None  # the take ``_ctx`` was made from
    _fixed: tuple[tuple[SampleEdit, ...], Take] | None = None  # the accepted fixes, the take with them

    @property
    def read_only(self) -> bool:
        """Another instance writes this take's review: this window only shows it."""
        return self.store is not None and self.store.read_only

    def fixed_take(self) -> Take:
        """The open take with its accepted fixes applied (``core.edits``): what the views show,
        the fills fill and the export writes."""
        if self.take is None:
            raise RuntimeError("no take is open")
        if self.session is None:
            return self.take
        edits = tuple(self.session.edits())
        if self._fixed is None or self._fixed[0] != edits or self._fixed[1].path != self.take.path:
            self._fixed = (edits, self.session.fixed_take(self.take))
        return self._fixed[1]

    def shown_positions(self) -> np.ndarray:
        """What the views draw before the fills go in: the fixed take, or, with a finding under
        review, its markers as recorded (``show_recorded``) or fixed, whether or not it is accepted."""
        fixed = self.fixed_take()
        s, key = self.session, self.finding
        if s is None or key is None or key not in s.findings or self.take is None:
            return fixed.positions
        e = s.findings.entry(key)
        accepted = e.decision == ACCEPTED
        if accepted != self.show_recorded:  # as the accepted fixes have it already
            return fixed.positions
        others = [f for f in s.findings.accepted() if f.key != key]
        return self.take.edited(edits_of(others if accepted else [*others, e.finding])).positions

    def fill_context(self) -> FillContext:
        """The open take, with its accepted fixes, as the engine sees it (units resolved once per
        take and set of fixes): a cut spike is missing there, a swap exchanged back."""
        fixed = self.fixed_take()
        if self._ctx is None or self._ctx_take is not fixed:
            self._ctx, self._ctx_take = FillContext.from_take(fixed), fixed
        return self._ctx

    def open(self, take: Take, session: ReviewSession, store: ReviewStore | None) -> None:
        """A new take: everything that belonged to the one before goes."""
        self.take, self.session, self.store = take, session, store
        self._ctx = self._ctx_take = self._fixed = None
        self.selected, self.selection = None, []
        self.finding, self.show_recorded = None, False
        self.display = TakeDisplay.of(self.fixed_take())
