"""Commands on a take's findings, hosted like the gap commands (``session.History``, the GUI's undo stack):
decide findings, and cut a stretch by hand. Each finds the session's gaps again (``ReviewSession.regap``)."""

from __future__ import annotations

from collections.abc import Iterable

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.check import Finding, Kind, hand_cut
from mocapfill_gui.review.session import ReviewSession
from mocapfill_gui.review.states import ACCEPTED, DECISIONS, State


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
