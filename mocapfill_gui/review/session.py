"""The review session: every gap of a take, its candidate fill and the technician's decision,
and the check's findings beside them (``fixes.py``), whose accepted fixes decide which gaps there are.

Changes go through small command objects with ``do``/``undo`` so that the GUI can host them in
a ``QUndoStack`` and the CLI and tests can use the plain ``History`` below; the session itself
never knows who drives it. After every change the session tells its listeners which gaps
changed and hands itself to the autosave hook, so a decision is on disk before the next one.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mocapfill_gui.core.edits import SampleEdit, edited_missing
from mocapfill_gui.core.gaps import Gap, gaps_of_mask
from mocapfill_gui.engine.api import GapFill, Unfillable
from mocapfill_gui.engine.grouping import group_gaps
from mocapfill_gui.review.fixes import Findings
from mocapfill_gui.review.provenance import Settings
from mocapfill_gui.review.states import (
    ACCEPTED,
    CANDIDATE,
    DECISIONS,
    PENDING,
    REJECTED,
    STATES,
    UNFILLED,
    State,
)

if TYPE_CHECKING:
    from mocapfill_gui.core.take import Take


__all__ = ["ACCEPTED", "CANDIDATE", "DECISIONS", "PENDING", "REJECTED", "STATES", "UNFILLED", "State"]


@dataclass
class GapEntry:
    gap: Gap
    candidate: GapFill | None = None
    candidate_id: str = ""  # names the candidate's values in the autosave
    decision: State | None = None  # ACCEPTED, REJECTED or None (pending)
    note: str = ""  # why the last fill request left this gap unfilled
    # the candidate a refill replaced, kept to compare with (both drawn; ``SwapCandidates``
    # makes it the one under review); the decision always concerns ``candidate``
    previous: GapFill | None = None
    previous_id: str = ""
    # the requests that made them (None: not known, a candidate from an older autosave); the
    # review keeps them beside the engine's outcomes, which it never changes
    request: Settings | None = None
    previous_request: Settings | None = None

    @property
    def state(self) -> State:
        if self.decision:
            return self.decision
        return State.CANDIDATE if self.candidate is not None else State.UNFILLED


class Command(Protocol):
    text: str

    def do(self, session: ReviewSession) -> list[Gap]: ...

    def undo(self, session: ReviewSession) -> list[Gap]: ...


Listener = Callable[[list[Gap]], None]


class ReviewSession:
    """All gaps of one take (in ``find_gaps`` order) and what has been decided about them."""

    def __init__(
        self,
        take_path: str,
        sha256: str,
        gaps: Iterable[Gap],
        labels: list[str],
        n_frames: int,
        rate: float,
        first_frame: int = 0,
        subjects: list[str] | None = None,
        missing: np.ndarray | None = None,
    ):
        """``labels``: how the technician knows each marker; ``first_frame``: the file's number
        of frame index 0; ``subjects``: the actor of each marker ("" none); ``missing``: the take's
        (frames, markers) missing samples as recorded, from which the gaps are found again when
        fixes are accepted (None: the gaps stay as given, and no fix can be decided)."""
        self.take_path = str(take_path)
        self.sha256 = sha256
        self.labels = list(labels)
        self.n_frames = int(n_frames)
        self.rate = float(rate)
        self.first_frame = int(first_frame)
        self.subjects = list(subjects) if subjects is not None else [""] * len(self.labels)
        self.entries: dict[Gap, GapEntry] = {g: GapEntry(g) for g in gaps}
        self.gaps: list[Gap] = list(self.entries)
        self.missing = missing
        self.findings = Findings()
        self._parked: dict[Gap, GapEntry] = {}  # entries of gaps an accepted fix closed, for its undo
        self.listeners: list[Listener] = []
        # told when the set of gaps changed (a fix was decided): views rebuild their rows
        self.regap_listeners: list[Callable[[], None]] = []
        self.finding_listeners: list[Callable[[], None]] = []  # told when a finding came, went or was decided
        self.autosave: Callable[[ReviewSession], None] | None = None
        # the prior chosen for this take ({"paths": [...], "label_map": [[take, db], ...]}), kept
        # with its review so it comes back with the take, whatever else is remembered
        self.prior_choice: dict | None = None
        self._groups: list[tuple[Gap, ...]] | None = None
        self._group_of: dict[Gap, tuple[Gap, ...]] | None = None

    # -- queries -----------------------------------------------------------------------
    def entry(self, gap: Gap) -> GapEntry:
        return self.entries[gap]

    def state(self, gap: Gap) -> str:
        return self.entries[gap].state

    def gaps_in(self, *states: str) -> list[Gap]:
        return [g for g, e in self.entries.items() if e.state in states]

    def counts(self) -> dict[State, int]:
        out = dict.fromkeys(STATES, 0)
        for e in self.entries.values():
            out[e.state] += 1
        return out

    def pending(self) -> list[Gap]:
        """Gaps with no decision yet (unfilled or waiting candidates)."""
        return [g for g, e in self.entries.items() if e.decision is None]

    def accepted_fills(self) -> dict[Gap, np.ndarray]:
        return {
            g: e.candidate.values for g, e in self.entries.items() if e.decision == ACCEPTED and e.candidate is not None
        }

    def label(self, gap: Gap) -> str:
        return self.labels[gap.marker] if 0 <= gap.marker < len(self.labels) else str(gap.marker)

    # -- groups: gaps that vanished together (a body part), reviewed as one -----------------
    @property
    def groups(self) -> list[tuple[Gap, ...]]:
        """Every gap in exactly one group, in take order; the same grouping ``auto`` uses, which
        (like every fill) runs per actor: two actors' gaps never share a group."""
        if self._groups is None:
            by_subject: dict[str, list[Gap]] = {}
            for g in self.gaps:
                by_subject.setdefault(self.subject(g), []).append(g)
            found = [tuple(gr.gaps) for mine in by_subject.values() for gr in group_gaps(mine)]
            self._groups = sorted(found, key=lambda grp: (min(g.start for g in grp), min(g.marker for g in grp)))
            self._group_of = {g: grp for grp in self._groups for g in grp}
        return self._groups

    def group_of(self, gap: Gap) -> tuple[Gap, ...]:
        self.groups  # noqa: B018 - computes the grouping once
        assert self._group_of is not None
        return self._group_of.get(gap, (gap,))

    def with_groups(self, gaps: Iterable[Gap]) -> list[Gap]:
        """``gaps`` and every gap grouped with them, in the order first met."""
        out: dict[Gap, None] = {}
        for g in gaps:
            for h in self.group_of(g):
                out[h] = None
        return list(out)

    def group_quality(self, gaps: Iterable[Gap]) -> float | None:
        """One figure for a group: the frame-weighted RMS of its candidates' estimates (None
        while any member has no candidate or no estimate)."""
        sq = frames = 0.0
        for g in gaps:
            c = self.entries[g].candidate
            if c is None or c.quality is None or not np.isfinite(c.quality):
                return None
            sq += c.quality**2 * g.frames
            frames += g.frames
        return float(np.sqrt(sq / frames)) if frames else None

    def subject(self, gap: Gap) -> str:
        return self.subjects[gap.marker] if 0 <= gap.marker < len(self.subjects) else ""

    def frames_text(self, gap: Gap) -> str:
        """The gap's frames as the file numbers them, first..last inclusive."""
        return f"{self.first_frame + gap.start}..{self.first_frame + gap.stop - 1}"

    # -- changes -----------------------------------------------------------------------
    def execute(self, cmd: Command) -> None:
        before = self.findings.version
        self._changed(cmd.do(self), self.findings.version != before)

    def revert(self, cmd: Command) -> None:
        before = self.findings.version
        self._changed(cmd.undo(self), self.findings.version != before)

    def note_unfillable(self, outcomes: Iterable[Unfillable]) -> None:
        """Remember why gaps stayed unfilled; informational, so not an undoable change."""
        changed = []
        for u in outcomes:
            if u.gap in self.entries:
                self.entries[u.gap].note = u.reason
                changed.append(u.gap)
        self._notify(changed)

    def restore(
        self,
        gap: Gap,
        candidate: GapFill | None,
        candidate_id: str,
        decision: str | None,
        previous: GapFill | None = None,
        previous_id: str = "",
        request: Settings | None = None,
        previous_request: Settings | None = None,
    ) -> None:
        """Put back what the autosave recorded, without making it an undoable step.

        ``decision`` as stored ("accepted", "rejected" or None); anything else is no decision."""
        e = self.entries[gap]
        e.candidate, e.candidate_id = candidate, candidate_id if candidate is not None else ""
        e.request = request if candidate is not None else None
        e.decision = State(decision) if decision in DECISIONS else None
        kept = previous is not None and candidate is not None
        e.previous, e.previous_id, e.previous_request = (
            (previous, previous_id, previous_request) if kept else (None, "", None)
        )

    def set_prior_choice(self, paths: list[str] | None, label_map=()) -> None:
        """Remember the prior chosen for this take ([]: its own frames only; None: nothing chosen);
        saved with the review, not an undoable step."""
        choice = (
            None if paths is None else {"paths": [str(p) for p in paths], "label_map": [list(p) for p in label_map]}
        )
        if choice == self.prior_choice:
            return
        self.prior_choice = choice
        if self.autosave is not None:
            self.autosave(self)

    # -- fixes: the findings beside the gaps ------------------------------------------------
    def edits(self) -> list[SampleEdit]:
        """The accepted fixes, as edits of the recorded samples in the order they apply."""
        return self.findings.edits()

    def fixed_take(self, take: Take) -> Take:
        """``take`` (as read from its file) with the accepted fixes applied: what is filled and exported."""
        return take.edited(self.edits())

    def recorded(self, markers: Iterable[int], start: int, stop: int) -> list[int]:
        """Those of ``markers`` with a sample in frames ``start:stop`` after the accepted fixes."""
        ms = list(markers)
        if self.missing is None:
            return ms
        miss = edited_missing(self.missing, self.edits())
        return [m for m in ms if not miss[start:stop, m].all()]

    def set_findings(self, findings: Iterable, checked: bool = True) -> None:
        """The check's findings for this take, all waiting (hand cuts stay); not an undoable step."""
        keep = [(e.finding, e.decision) for e in self.findings.entries.values() if e.finding.kind == "cut"]
        self.findings.restore([*((f, None) for f in findings), *keep], checked)
        self._changed(self.regap(), findings=True)

    def regap(self) -> list[Gap]:
        """Find the gaps again after the accepted fixes changed; returns the gaps that came (those
        that went are told by ``regap_listeners``, which views rebuild on).

        A gap that stays keeps its entry; one that goes is parked with its candidates, and one that
        comes back (the fix undone) has them again."""
        if self.missing is None:
            return []
        report = gaps_of_mask(edited_missing(self.missing, self.edits()))
        new = report.gaps
        old = set(self.gaps)
        if set(new) == old:
            return []
        for g in old - set(new):
            self._parked[g] = self.entries.pop(g)
        for g in new:
            if g not in self.entries:
                self.entries[g] = self._parked.pop(g) if g in self._parked else GapEntry(g)
        self.entries = {g: self.entries[g] for g in new}
        self.gaps = list(new)
        self._groups = self._group_of = None
        for fn in list(self.regap_listeners):
            fn()
        return sorted(set(new) - old)

    def with_previous(self, gaps: Iterable[Gap]) -> list[Gap]:
        """Those of ``gaps`` that hold a second candidate to switch to."""
        return [g for g in gaps if g in self.entries and self.entries[g].previous is not None]

    def _changed(self, gaps: list[Gap], findings: bool = False) -> None:
        if self.autosave is not None:
            self.autosave(self)
        self._notify(gaps)
        if findings:
            for fn in list(self.finding_listeners):
                fn()

    def _notify(self, gaps: list[Gap]) -> None:
        if gaps:
            for fn in list(self.listeners):
                fn(gaps)


# -- commands ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Snapshot:
    """What a gap holds: its candidates (A and B) with their ids and requests, and the decision."""

    candidate: GapFill | None
    candidate_id: str
    request: Settings | None
    decision: State | None
    previous: GapFill | None
    previous_id: str
    previous_request: Settings | None


def _snapshot(session: ReviewSession, gaps: Iterable[Gap]) -> dict[Gap, _Snapshot]:
    out = {}
    for g in gaps:
        e = session.entries[g]
        out[g] = _Snapshot(
            e.candidate, e.candidate_id, e.request, e.decision, e.previous, e.previous_id, e.previous_request
        )
    return out


def _put_back(session: ReviewSession, before: dict[Gap, _Snapshot]) -> list[Gap]:
    for g, b in before.items():
        e = session.entries[g]
        e.candidate, e.candidate_id, e.request, e.decision = b.candidate, b.candidate_id, b.request, b.decision
        e.previous, e.previous_id, e.previous_request = b.previous, b.previous_id, b.previous_request
    return list(before)


def new_candidate_id() -> str:
    return uuid.uuid4().hex[:16]


class SetCandidates:
    """New candidate fills (a fill, or a refill with changed parameters); clears decisions.

    The candidate a refill replaces stays as the gap's previous one, to compare with, unless
    ``keep_previous`` (a running fill replacing its own earlier result: the candidate from
    before that fill is the one worth comparing with)."""

    def __init__(
        self,
        session: ReviewSession,
        fills: Iterable[GapFill],
        text: str = "",
        ids: dict[Gap, str] | None = None,
        keep_previous: bool | Collection[Gap] = False,
        request: Settings | None = None,
    ):
        """``ids``: candidate ids whose values the autosave already wrote (``ReviewStore.prewrite``);
        ``request``: the settings the fills were asked with, kept beside them (a fill already
        held keeps the request that made it)."""
        self.request = request
        self.fills = [f for f in fills if f.gap in session.entries]
        if not self.fills:
            raise ValueError("none of the fills belongs to a gap of this take")
        ids = ids or {}
        self.ids = {f.gap: ids.get(f.gap) or new_candidate_id() for f in self.fills}
        self.keep_previous = keep_previous
        self.before = _snapshot(session, self.ids)
        methods = sorted({f.method for f in self.fills})
        n = len(self.fills)
        self.text = text or f"Fill {n} gap{'s' if n != 1 else ''} ({', '.join(methods)})"

    def do(self, session: ReviewSession) -> list[Gap]:
        for f in self.fills:
            e = session.entries[f.gap]
            keep = self.keep_previous if isinstance(self.keep_previous, bool) else f.gap in self.keep_previous
            request = e.request if e.candidate is f else e.previous_request if e.previous is f else self.request
            if not keep and e.candidate is not None and e.candidate is not f:
                e.previous, e.previous_id, e.previous_request = e.candidate, e.candidate_id, e.request
            e.candidate, e.candidate_id, e.decision, e.note = f, self.ids[f.gap], None, ""
            e.request = request
        return list(self.ids)

    def undo(self, session: ReviewSession) -> list[Gap]:
        return _put_back(session, self.before)


class SwapCandidates:
    """Make each gap's previous candidate the one under review (A/B), and the current one the
    previous. A decision concerned the candidate it was made on, so it is cleared."""

    def __init__(self, session: ReviewSession, gaps: Iterable[Gap], text: str = ""):
        self.gaps = session.with_previous(gaps)
        if not self.gaps:
            raise ValueError("nothing to switch: the selected gaps have no second candidate (refill to get one)")
        self.before = _snapshot(session, self.gaps)
        first = self.gaps[0]
        other = session.entries[first].previous
        n = len(self.gaps)
        self.text = text or (
            f"Switch {session.label(first)} {session.frames_text(first)} to the other candidate "
            f"({other.method if other is not None else ''})"
            if n == 1
            else f"Switch {n} gaps to their other candidates"
        )

    def do(self, session: ReviewSession) -> list[Gap]:
        for g in self.gaps:
            e = session.entries[g]
            e.candidate, e.previous = e.previous, e.candidate
            e.candidate_id, e.previous_id = e.previous_id, e.candidate_id
            e.request, e.previous_request = e.previous_request, e.request
            e.decision = None
        return list(self.gaps)

    def undo(self, session: ReviewSession) -> list[Gap]:
        return _put_back(session, self.before)


def snapshot(session: ReviewSession, gaps: Iterable[Gap]) -> dict[Gap, _Snapshot]:
    """What ``gaps`` hold now (candidate, its id, decision), for ``TakeBack``."""
    return _snapshot(session, gaps)


class TakeBack:
    """Put gaps back as a snapshot had them: the candidates a cancelled fill had shown go."""

    def __init__(self, session: ReviewSession, target: dict[Gap, _Snapshot], text: str = ""):
        self.target = {g: v for g, v in target.items() if g in session.entries}
        if not self.target:
            raise ValueError("nothing to take back")
        self.before = _snapshot(session, self.target)
        n = len(self.target)
        self.text = text or f"Take back {n} candidate{'s' if n != 1 else ''} of a cancelled fill"

    def do(self, session: ReviewSession) -> list[Gap]:
        return _put_back(session, self.target)

    def undo(self, session: ReviewSession) -> list[Gap]:
        return _put_back(session, self.before)


class Decide:
    """Accept or reject gaps, or clear the decision (``decision=None``)."""

    def __init__(self, session: ReviewSession, gaps: Iterable[Gap], decision: State | None, text: str = ""):
        if decision is not None and decision not in DECISIONS:
            raise ValueError(f"decision must be one of {', '.join(DECISIONS)} or None, not {decision!r}")
        decision = State(decision) if decision is not None else None
        gaps = [g for g in gaps if g in session.entries]
        if decision == ACCEPTED:
            gaps = [g for g in gaps if session.entries[g].candidate is not None]
        self.gaps = [g for g in gaps if session.entries[g].decision != decision]
        if not self.gaps:
            raise ValueError(_nothing_to_do(decision))
        self.decision = decision
        self.before = _snapshot(session, self.gaps)
        n = len(self.gaps)
        verb = {ACCEPTED: "Accept", REJECTED: "Reject", None: "Reopen"}[decision]
        first = self.gaps[0]  # frames first..last, the file's numbers, as the table and timeline show them
        self.text = text or (
            f"{verb} {session.label(first)} {session.frames_text(first)}" if n == 1 else f"{verb} {n} gaps"
        )

    def do(self, session: ReviewSession) -> list[Gap]:
        for g in self.gaps:
            session.entries[g].decision = self.decision
        return list(self.gaps)

    def undo(self, session: ReviewSession) -> list[Gap]:
        return _put_back(session, self.before)


def _nothing_to_do(decision: State | None) -> str:
    if decision == ACCEPTED:
        return "nothing to accept: the selected gaps have no candidate fill or are already accepted"
    return f"nothing to change: the selected gaps are already {decision or 'pending'}"


class History:
    """A plain undo stack for use without Qt (CLI, tests); the GUI uses QUndoStack instead."""

    def __init__(self, session: ReviewSession):
        self.session = session
        self.done: list[Command] = []
        self.undone: list[Command] = []

    def push(self, cmd: Command) -> None:
        self.session.execute(cmd)
        self.done.append(cmd)
        self.undone.clear()

    def undo(self) -> bool:
        if not self.done:
            return False
        cmd = self.done.pop()
        self.session.revert(cmd)
        self.undone.append(cmd)
        return True

    def redo(self) -> bool:
        if not self.undone:
            return False
        cmd = self.undone.pop()
        self.session.execute(cmd)
        self.done.append(cmd)
        return True
