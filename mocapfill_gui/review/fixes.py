"""The review of a take's findings beside its gaps: the check's swaps, spikes and fragments, and hand cuts.

A finding is decided like a fill -- accepted, rejected, reopened, each an undoable command -- and
an accepted finding's fix is an edit of the recorded samples (``core.edits``). The edits change
which samples are missing, so the session finds its gaps again after every decision
(``ReviewSession.regap``): a cut spike becomes a gap to fill, a labelled fragment closes one. A
gap that goes away keeps its candidates, parked, and has them back when the decision is undone.

A hand cut is a stretch of one or more markers the technician marked bad: a finding of its own
kind, accepted as it is made, so it becomes a gap at once; undoing the cut removes it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mocapfill_gui.core.edits import SampleEdit
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.check import Finding, Kind, edits_of, hand_cut
from mocapfill_gui.review.states import ACCEPTED, CANDIDATE, DECISIONS, State

if TYPE_CHECKING:
    from mocapfill_gui.review.session import ReviewSession


@dataclass
class FindingEntry:
    finding: Finding
    decision: State | None = None  # ACCEPTED, REJECTED or None (waiting)

    @property
    def state(self) -> State:
        return self.decision or CANDIDATE


class Findings:
    """The findings of one take, in take order, and what has been decided about them."""

    def __init__(self) -> None:
        self.entries: dict[str, FindingEntry] = {}
        self.checked = False  # the check has run on this take: its findings are these (maybe none)
        self.version = 0  # counts changes, so the session can tell its listeners

    def __len__(self) -> int:
        return len(self.entries)

    def __contains__(self, key: str) -> bool:
        return key in self.entries

    def entry(self, key: str) -> FindingEntry:
        return self.entries[key]

    @property
    def keys(self) -> list[str]:
        return list(self.entries)

    def put(self, finding: Finding, decision: State | None = None) -> None:
        self.entries[finding.key] = FindingEntry(finding, decision)
        self._sort()
        self.version += 1

    def remove(self, key: str) -> None:
        self.entries.pop(key, None)
        self.version += 1

    def decide(self, key: str, decision: State | None) -> None:
        self.entries[key].decision = decision
        self.version += 1

    def _sort(self) -> None:
        order = sorted(self.entries.values(), key=lambda e: (e.finding.start, e.finding.markers, e.finding.kind))
        self.entries = {e.finding.key: e for e in order}

    def accepted(self) -> list[Finding]:
        return [e.finding for e in self.entries.values() if e.decision == ACCEPTED]

    def edits(self) -> list[SampleEdit]:
        """The accepted fixes as edits of the recorded samples, in the order they apply."""
        return edits_of(self.accepted())

    def in_states(self, *states: State) -> list[str]:
        return [k for k, e in self.entries.items() if e.state in states]

    def counts(self) -> dict[State, int]:
        out = dict.fromkeys((CANDIDATE, *DECISIONS), 0)
        for e in self.entries.values():
            out[e.state] += 1
        return out

    def fragment_for(self, gap: Gap) -> Finding | None:
        """The waiting fragment that lies in ``gap`` of its marker: that gap's first candidate."""
        for e in self.entries.values():
            if e.decision is None and e.finding.fills(gap):
                return e.finding
        return None

    def restore(self, items: Iterable[tuple[Finding, str | None]], checked: bool) -> None:
        """Put back what the autosave recorded, without making it an undoable step."""
        self.entries = {}
        for f, decision in items:
            self.entries[f.key] = FindingEntry(f, State(decision) if decision in DECISIONS else None)
        self._sort()
        self.checked = checked
        self.version += 1


# -- commands ---------------------------------------------------------------------------


class DecideFindings:
    """Accept or reject findings, or clear the decision (``decision=None``); the gaps follow."""

    def __init__(self, session: ReviewSession, keys: Iterable[str], decision: State | None, text: str = ""):
        if decision is not None and decision not in DECISIONS:
            raise ValueError(f"decision must be one of {', '.join(DECISIONS)} or None, not {decision!r}")
        found = session.findings
        self.decision = State(decision) if decision is not None else None
        self.before = {k: found.entry(k).decision for k in keys if k in found}
        self.before = {k: d for k, d in self.before.items() if d != self.decision}
        if not self.before:
            raise ValueError(f"nothing to change: the selected findings are already {decision or 'waiting'}")
        verb = {ACCEPTED: "Accept", State.REJECTED: "Reject", None: "Reopen"}[self.decision]
        first = found.entry(next(iter(self.before))).finding
        n = len(self.before)
        self.text = text or (f"{verb} {describe(session, first)}" if n == 1 else f"{verb} {n} findings")

    def do(self, session: ReviewSession) -> list[Gap]:
        for k in self.before:
            session.findings.decide(k, self.decision)
        return session.regap()

    def undo(self, session: ReviewSession) -> list[Gap]:
        for k, d in self.before.items():
            session.findings.decide(k, d)
        return session.regap()


class HandCut:
    """Mark frames ``start:stop`` of ``markers`` bad: they become a gap, reviewed and exported like
    the others; undoing the cut gives the samples back."""

    def __init__(self, session: ReviewSession, markers: Iterable[int], start: int, stop: int, text: str = ""):
        ms = sorted({int(m) for m in markers})
        if not ms or any(not 0 <= m < len(session.labels) for m in ms):
            raise ValueError("choose the markers to cut")
        if not 0 <= start < stop <= session.n_frames:
            raise ValueError(f"frames {start}..{stop} lie outside the take (0..{session.n_frames})")
        recorded = session.recorded(ms, start, stop)
        if not recorded:
            raise ValueError("nothing to cut: those samples are missing already")
        self.finding = hand_cut(tuple(recorded), start, stop)
        if self.finding.key in session.findings:
            raise ValueError("that stretch is cut already")
        self.text = text or f"Cut {where(session, self.finding)}"

    def do(self, session: ReviewSession) -> list[Gap]:
        session.findings.put(self.finding, ACCEPTED)
        return session.regap()

    def undo(self, session: ReviewSession) -> list[Gap]:
        session.findings.remove(self.finding.key)
        return session.regap()


def where(session: ReviewSession, f: Finding) -> str:
    """ "LWRA LWRB 201..260": a finding's markers and frames as the file numbers them."""
    names = " ".join(session.labels[m] if 0 <= m < len(session.labels) else str(m) for m in f.markers)
    return f"{names} {session.first_frame + f.start}..{session.first_frame + f.stop - 1}"


def describe(session: ReviewSession, f: Finding) -> str:
    """ "swap LWRA LWRB 201..260", as the undo history and the table name a finding."""
    return f"{'hand cut' if f.kind == Kind.HAND_CUT else f.kind} {where(session, f)}"
