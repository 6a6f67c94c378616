"""Where a gap or a finding stands in the review. Values are what the autosave stores."""

from __future__ import annotations

from enum import StrEnum


class State(StrEnum):
    UNFILLED = "unfilled"  # no candidate fill yet
    CANDIDATE = "candidate"  # a fill (or a finding's fix) waits for a decision
    ACCEPTED = "accepted"  # goes into the exported file
    REJECTED = "rejected"  # stays missing (a rejected fix: the samples stay as recorded)


UNFILLED, CANDIDATE, ACCEPTED, REJECTED = State.UNFILLED, State.CANDIDATE, State.ACCEPTED, State.REJECTED
STATES = tuple(State)
DECISIONS = (State.ACCEPTED, State.REJECTED)
PENDING = (State.UNFILLED, State.CANDIDATE)
