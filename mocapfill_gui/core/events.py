"""Events recorded in a C3D file (the EVENT group): foot strikes, toe-offs, marks set in Nexus or QTM.

``EVENT:TIMES`` holds (minutes, seconds) per event, counted so that the file's frame 1 is at
time 0; ``LABELS``, ``CONTEXTS`` ("Left", "Right", "General") and ``DESCRIPTIONS`` name them.
Files disagree in the details (no contexts, fewer labels than times, a single time row), so
every field is read defensively: what cannot be read is left out, never guessed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.c3d_format import Layout

MAX_EVENTS = 10_000


@dataclass(frozen=True)
class Event:
    label: str
    context: str  # "Left", "Right", "General" or "" when the file does not say
    time_s: float  # as stored
    frame: int  # 0-based index into the take's frames (may lie outside the take)
    description: str = ""

    @property
    def text(self) -> str:
        side = f"{self.context} " if self.context and self.context.lower() != "general" else ""
        return f"{side}{self.label}".strip() or "event"


def _strings(value, n: int) -> list[str]:
    if isinstance(value, str):
        items = [value] if value else []
    elif isinstance(value, list):
        items = [str(v) for v in value]
    else:
        items = []
    return [s.strip() for s in items[:n]] + [""] * max(0, n - len(items))


def _times(value, dims: tuple[int, ...]) -> np.ndarray:
    """Seconds of each event from TIMES (2 x n: minutes and seconds; or one row of seconds)."""
    if not isinstance(value, np.ndarray) or value.size == 0:
        return np.zeros(0)
    flat = value.astype(np.float64).ravel()
    if len(dims) >= 2 and dims[0] == 2 and flat.size % 2 == 0:
        pairs = flat.reshape(-1, 2)  # stored first dimension fastest: (minutes, seconds) per event
        return pairs[:, 0] * 60.0 + pairs[:, 1]
    return flat


def take_events(layout: Layout, rate: float, first_frame: int) -> list[Event]:
    """The file's events in time order; [] when it has none or they cannot be read."""
    group = layout.parameters.get("EVENT", {})
    times_p = group.get("TIMES")
    if times_p is None or rate <= 0:
        return []
    times = _times(times_p.value, times_p.dims)
    used = group.get("USED")
    if used is not None and isinstance(used.value, np.ndarray) and used.value.size:
        times = times[: max(0, int(used.value.ravel()[0]))]
    times = times[:MAX_EVENTS]
    n = len(times)
    labels = _strings(group["LABELS"].value if "LABELS" in group else None, n)
    contexts = _strings(group["CONTEXTS"].value if "CONTEXTS" in group else None, n)
    descriptions = _strings(group["DESCRIPTIONS"].value if "DESCRIPTIONS" in group else None, n)
    out = []
    for t, lab, ctx, desc in zip(times, labels, contexts, descriptions):
        if not np.isfinite(t) or abs(t) > 1e7:
            continue
        number = int(round(t * rate)) + 1  # the file's frame number: frame 1 is at time 0
        out.append(Event(lab, ctx, float(t), number - int(first_frame), desc))
    return sorted(out, key=lambda e: (e.frame, e.label))
