"""What a check finds: a fault, the markers and frames it concerns, the fix it proposes, and why.

A finding is reviewed like a fill: accepted (its fix goes into the cleaned take), rejected or
undone. Its fix is an edit of recorded samples (``core.edits``): a swap is exchanged back, a
spike (or a stretch the technician marks bad) is cut and becomes a gap for the fill, and an
unlabelled fragment is labelled -- its samples, residuals and camera masks, as the file had them,
become the marker's.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum

from mocapfill_gui.core.edits import EditKind, SampleEdit
from mocapfill_gui.core.gaps import Gap


class Kind(StrEnum):
    """What was found. Values are what the autosave and ``mocapfill check --json`` store."""

    SWAP = "swap"  # markers (a, b) exchanged their labels over the frames
    SPIKE = "spike"  # marker (m,) jumped away and back: a ghost took its label
    FRAGMENT = "fragment"  # marker (fragment, m): an unlabelled trajectory is m over m's gap
    HAND_CUT = "cut"  # markers (m, ...) marked bad by the technician


KINDS = (Kind.SWAP, Kind.SPIKE, Kind.FRAGMENT)  # what a check looks for; hand cuts come from people
FindingKind = Kind  # as the engine's front door names them
FINDING_KINDS = KINDS
FIX_TEXT = {Kind.SWAP: "swap back", Kind.SPIKE: "cut", Kind.FRAGMENT: "label the fragment", Kind.HAND_CUT: "cut"}


@dataclass(frozen=True)
class Finding:
    """One fault over frames ``start:stop`` (0-based, stop exclusive)."""

    kind: Kind
    start: int
    stop: int
    markers: tuple[int, ...]
    confidence: float  # 0..1: how sure the check is that the fix is right
    basis: str  # why, in words ("exchanging them mends 9 of 10 ties ...")
    score: float = 0.0  # the hypothesis' gain in cost (larger: more evidence); 0 for a hand cut

    @property
    def frames(self) -> int:
        return self.stop - self.start

    @property
    def edit(self) -> SampleEdit:
        """The fix, as an edit of the recorded samples."""
        if self.kind == Kind.SWAP:
            return SampleEdit(EditKind.SWAP, self.start, self.stop, self.markers)
        if self.kind == Kind.FRAGMENT:
            return SampleEdit(EditKind.RELABEL, self.start, self.stop, self.markers)
        return SampleEdit(EditKind.CUT, self.start, self.stop, self.markers)

    @property
    def fix(self) -> str:
        return FIX_TEXT[self.kind]

    @property
    def target(self) -> int:
        """The marker a technician thinks of this finding as belonging to."""
        return self.markers[1] if self.kind == Kind.FRAGMENT else self.markers[0]

    @property
    def key(self) -> str:
        """Stable identifier for the review session and its autosave."""
        return f"{self.kind}:{'-'.join(str(m) for m in self.markers)}:{self.start}:{self.stop}"

    def fills(self, gap: Gap) -> bool:
        """A fragment that lies inside ``gap`` of its marker: that gap's first candidate."""
        inside = gap.start <= self.start < self.stop <= gap.stop
        return self.kind == Kind.FRAGMENT and gap.marker == self.markers[1] and inside

    def to_record(self) -> dict:
        return {
            "kind": str(self.kind),
            "start": self.start,
            "stop": self.stop,
            "markers": list(self.markers),
            "confidence": round(float(self.confidence), 4),
            "basis": self.basis,
            "score": round(float(self.score), 3),
        }

    @classmethod
    def from_record(cls, rec) -> Finding:
        """The finding a record describes; ``ValueError`` when it is damaged."""
        if not isinstance(rec, dict):
            raise ValueError("a finding is not a record")
        try:
            f = cls(
                Kind(rec["kind"]),
                int(rec["start"]),
                int(rec["stop"]),
                tuple(int(m) for m in rec["markers"]),
                float(rec.get("confidence", 1.0)),
                str(rec.get("basis", "")),
                float(rec.get("score", 0.0)),
            )
        except (KeyError, TypeError, ValueError):
            raise ValueError("a finding's record is damaged") from None
        if not (0.0 <= f.confidence <= 1.0) or f.start >= f.stop or not f.markers:
            raise ValueError("a finding's record is damaged")
        return f


def hand_cut(markers: tuple[int, ...], start: int, stop: int) -> Finding:
    """A stretch the technician marked bad."""
    ms = tuple(sorted(set(markers)))
    return Finding(Kind.HAND_CUT, start, stop, ms, 1.0, "marked bad by hand")


FIX_ORDER = {Kind.SWAP: 0, Kind.SPIKE: 1, Kind.FRAGMENT: 2, Kind.HAND_CUT: 3}


def fix_order(findings: Iterable[Finding]) -> list[Finding]:
    """Findings in the order their fixes apply: the check found spikes on the take with its swaps
    exchanged back (a spike's marker is the one labelled so after the swaps), fragments against its
    recorded gaps, and a hand cut removes whatever the other fixes left there."""
    return sorted(findings, key=lambda f: (FIX_ORDER[f.kind], f.start, f.markers))


def edits_of(findings: Iterable[Finding]) -> list[SampleEdit]:
    """The fixes of ``findings`` as edits of the recorded samples, in the order they apply."""
    return [f.edit for f in fix_order(findings)]
