"""The review of a take's findings beside its gaps: the check's swaps, spikes and fragments, and hand cuts.

A finding is decided like a fill -- accepted, rejected, reopened, each an undoable command
(``fix_commands.py``) -- and an accepted finding's fix is an edit of the recorded samples
(``core.edits``). The edits change which samples are missing, so the session finds its gaps again
after every decision (``ReviewSession.regap``): a cut spike becomes a gap to fill, a labelled
fragment closes one. A gap that goes away keeps its candidates, parked, and has them back when the
decision is undone.

A hand cut is a stretch of one or more markers the technician marked bad: a finding of its own
kind, accepted as it is made, so it becomes a gap at once; undoing the cut removes it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from mocapfill_gui.core.edits import SampleEdit
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.check import Finding, edits_of
from mocapfill_gui.review.states import ACCEPTED, CANDIDATE, DECISIONS, State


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
