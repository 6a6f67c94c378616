"""What the commands share: usage errors, choosing markers by subject, lengths and frame numbers.

Frames are shown as the file numbers them (the header's first frame, as Nexus and QTM do),
``first..last`` inclusive; lengths a person reads are in millimetres whatever the file's unit.
"""

from __future__ import annotations

import math
import re

from mocapfill_gui.cli.usage import UsageError
from mocapfill_gui.core.errors import TakeError, TruncatedTake
from mocapfill_gui.core.subjects import MarkerChoiceError, resolve_markers, resolve_subject
from mocapfill_gui.core.take import Take, load_take
from mocapfill_gui.engine import UNIT_SCALE

LENGTH_UNIT = "mm"


def add_truncation_option(p) -> None:
    p.add_argument(
        "--accept-truncated",
        action="store_true",
        help="read a take cut short (fewer frames than it states) as its complete frames, with a warning; "
        "without it such a take is an error",
    )


def with_truncation_hint(e: TruncatedTake) -> TruncatedTake:
    return TruncatedTake(e.path, f"{e.problem}; give --accept-truncated to use those {e.held} frames", e.held)


def read_take(path: str, args) -> Take:
    """The take a command was given, read as ``--accept-truncated`` asks."""
    try:
        return load_take(path, accept_truncated=bool(getattr(args, "accept_truncated", False)))
    except TruncatedTake as e:
        raise with_truncation_hint(e) from None


def frames_text(take: Take, start: int, stop: int) -> str:
    """0-based ``start:stop`` (stop exclusive) as the file's own inclusive ``first..last``."""
    return f"{take.frame_number(start)}..{take.frame_number(stop - 1)}"


def to_mm(value: float | None, units: str) -> float | None:
    """A length in the take's units as millimetres (None stays None; unknown units are taken as mm)."""
    if value is None:
        return None
    return float(value) * UNIT_SCALE.get(units, 1.0)


def length_text(value_mm: float | None) -> str:
    return "no estimate" if value_mm is None else f"{value_mm:.1f} {LENGTH_UNIT}"


_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(mm|cm|m)?\s*$")


def parse_length_mm(text: str, option: str) -> float:
    """``20``, ``20mm``, ``2cm`` or ``0.02m`` as millimetres (a bare number is millimetres)."""
    m = _LENGTH.match(str(text))
    if not m:
        raise UsageError(f"{option} needs a length such as 20 (mm), 20mm, 2cm or 0.02m, not {text!r}")
    value = float(m.group(1)) * UNIT_SCALE[m.group(2) or "mm"]
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"{option} must be a positive length, not {text!r}")
    return value


def pick_subject(take: Take, subject: str | None) -> str | None:
    if subject is None:
        return None
    try:
        return resolve_subject(take.subject_of, subject)
    except MarkerChoiceError as e:
        raise UsageError(e.problem) from None


def pick_markers(take: Take, names: list[str] | None, subject: str | None) -> list[int] | None:
    """Marker indices the user named (``Ben:LWRA``, a file label, or a bare label that is unique),
    every marker of ``subject``, or None for all. An ambiguous name is a usage error listing
    the choices; an unknown one is a ``TakeError`` (exit 1, as any bad input)."""
    if names:
        try:
            return resolve_markers(take.labels, take.canonical, take.subject_of, names, subject)
        except MarkerChoiceError as e:
            if e.ambiguous:
                raise UsageError(e.problem) from None
            raise TakeError(take.path, e.problem) from None
    if subject is not None:
        return [i for i, s in enumerate(take.subject_of) if s == subject]
    return None


def marker_name(take: Take, marker: int) -> str:
    return take.display_labels[marker]


def check_prior_sources(sources: list[str] | None) -> None:
    """Every ``--prior`` names a database, a C3D file or a folder holding C3D files — checked before
    any take is read, so a typo costs a message, not a fill without the intended prior."""
    from pathlib import Path

    for s in sources or []:
        p = Path(s).expanduser()
        if not p.exists():
            raise UsageError(f"--prior {s}: no such database, file or folder")
        if p.is_dir() and not (p / "manifest.json").is_file():
            if not any(q.suffix.lower() == ".c3d" for q in p.rglob("*") if q.is_file()):
                raise UsageError(f"--prior {s}: the folder is neither a prior database nor holds any .c3d take")


def positive_number(text: str, option: str, *, whole: bool = False, most: float | None = None) -> float:
    """A finite number > 0 (and <= ``most``), else a UsageError naming the option."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UsageError(f"{option} needs a number, not {text!r}") from None
    if not math.isfinite(value) or value <= 0 or (whole and value != int(value)):
        raise UsageError(f"{option} must be a positive {'whole ' if whole else ''}number, not {text}")
    if most is not None and value > most:
        raise UsageError(f"{option} must be at most {most:g}, not {text}")
    return value


_DURATION = re.compile(r"^\s*([-+]?(?:nan|inf|[0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?))\s*(s|f)?\s*$", re.IGNORECASE)


def parse_max_gap(text: str, option: str = "--max-gap") -> tuple[float | None, int | None]:
    """``1.5`` or ``1.5s`` (seconds, a bare number as before) or ``120f`` (frames) as
    (seconds, frames), one of them None: Nexus and QTM users think of gap lengths in frames."""
    m = _DURATION.match(str(text))
    if not m:
        raise UsageError(f"{option} needs a length such as 1.5 (seconds), 1.5s or 120f (frames), not {text!r}")
    value = float(m.group(1))
    if (m.group(2) or "").lower() == "f":
        if not (math.isfinite(value) and value >= 1 and value == int(value)):
            raise UsageError(f"{option} must be a positive whole number of frames, not {text!r}")
        return None, int(value)
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} must be a positive number of seconds, not {text!r}")
    return value, None
