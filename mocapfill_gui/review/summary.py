"""What a bulk decision or an export did, in words: accepted, rejected, and left missing.

A technician who exports must know what went into the file and what did not; these build those
sentences (Qt-free, so CLI and GUI agree). "Accept all better than" says its own in review/ranges.py.
"""

from __future__ import annotations

from collections.abc import Sequence

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, UNFILLED, ReviewSession

LISTED = 6  # gaps named one by one before "and N more"


def _plural(n: int, word: str, many: str | None = None) -> str:
    return f"{n} {word if n == 1 else many or word + 's'}"


def named(session: ReviewSession, gaps: Sequence[Gap], to_mm: float | None = None) -> str:
    """ "LELB 504..683 (2.1 mm), RFIN 504..683 (3.0 mm) and 4 more"; estimates shown when ``to_mm``."""

    def one(g: Gap) -> str:
        c = session.entries[g].candidate
        q = f" ({c.quality * to_mm:.1f} mm)" if to_mm is not None and c is not None and c.quality is not None else ""
        return f"{session.label(g)} {session.frames_text(g)}{q}"

    shown = ", ".join(one(g) for g in gaps[:LISTED])
    return shown + (f" and {len(gaps) - LISTED} more" if len(gaps) > LISTED else "")


def left_missing(session: ReviewSession) -> str:
    """What an export leaves missing, as a sentence ("" when every gap is filled and accepted)."""
    rejected = session.gaps_in(REJECTED)
    waiting = session.gaps_in(CANDIDATE)
    unfilled = session.gaps_in(UNFILLED)
    parts = []
    if rejected:
        parts.append(f"{_plural(len(rejected), 'rejected gap')} ({named(session, rejected)})")
    if waiting:
        parts.append(f"{_plural(len(waiting), 'candidate')} not accepted ({named(session, waiting)})")
    if unfilled:
        parts.append(f"{_plural(len(unfilled), 'unfilled gap')} ({named(session, unfilled)})")
    if not parts:
        return ""
    return "Left missing in the exported file: " + "; ".join(parts) + "."


def fixes_text(session: ReviewSession) -> str:
    """What an export does with the findings ("" for a take without any): accepted fixes are written,
    waiting and rejected ones leave the samples as recorded."""
    if not len(session.findings):
        return ""
    c = session.findings.counts()
    text = f"{_plural(c[ACCEPTED], 'accepted fix', 'accepted fixes')} written"
    rest = [f"{n} {w}" for n, w in ((c[CANDIDATE], "waiting"), (c[REJECTED], "rejected")) if n]
    return text + (f"; {' and '.join(rest)} left as recorded" if rest else "") + "."


def export_summary(session: ReviewSession, fills: int, samples: int, path: str, what: str = "") -> str:
    """After an export: what was written, and what stays missing."""
    head = f"Wrote {what or ''}{_plural(fills, 'accepted fill')} ({samples:,} samples) to\n{path}"
    fixes = fixes_text(session)
    if fixes:
        head += f"\n\nFindings: {fixes}"
    missing = left_missing(session)
    if not missing:
        return head + "\n\nEvery gap of the take is filled with an accepted fill."
    return f"{head}\n\n{missing}"


def export_question(session: ReviewSession) -> str:
    """Asked before an export that leaves gaps without a decision."""
    pending = session.pending()
    accepted = session.gaps_in(ACCEPTED)
    return (
        f"{len(pending)} of {len(session.gaps)} gaps have no decision yet; they will stay missing in the exported "
        f"file, as will the {len(session.gaps_in(REJECTED))} rejected ones (only the {len(accepted)} accepted "
        f"fills are written).\n\nExport anyway?"
    )
