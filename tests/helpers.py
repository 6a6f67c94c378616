"""Test helpers: cut gaps into a real take by rewriting its samples as missing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.take import Take


def write_with_gaps(take: Take, cuts: list[tuple[int, int, int]], out: Path) -> Path:
    """Copy of ``take``'s file with (marker, start, stop) samples marked missing (residual -1)."""
    data = bytearray(take.path.read_bytes())
    buf = np.frombuffer(data, dtype=np.uint8)
    lay = take.layout
    for marker, start, stop in cuts:
        offs = fmt.sample_offsets(lay, np.arange(start, stop), marker)
        if lay.is_float:
            word = np.frombuffer(fmt.encode_float(np.array([-1.0], np.float32), lay.processor), np.uint8)
            buf[offs[:, None] + 12 + np.arange(4)] = word
        else:
            buf[offs[:, None] + 6 + np.arange(2)] = np.frombuffer(np.array([-1], "<i2").tobytes(), np.uint8)
    out.write_bytes(bytes(data))
    return out
