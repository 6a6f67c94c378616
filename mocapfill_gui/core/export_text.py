"""Marker trajectories as TRC (what OpenSim reads) and CSV, with the accepted fills put in.

Both carry the file's own frame numbers and a time from 0 at the take's first frame
(OpenSim: t = (frame - OrigDataStartFrame) / DataRate), positions in the take's units, and
leave a missing sample's three fields empty. Written like the C3D export: to a temporary,
read back and checked, then renamed into place.

A label is text from the file: a tab in it would shift every later TRC column by one, a line
break (CR, LF, FF, 0x1C-0x1E, U+0085, U+2028, U+2029: whatever ``str.splitlines`` splits on)
would start a new row. Such characters, and every other control character, are written as
visible escapes (``\\x09``, ``\\u2028``), so each column keeps its own name. A CSV cell starting
with ``=``, ``+``, ``-`` or ``@`` would run as a formula in a spreadsheet: its header cells get
a leading ``'`` (the spreadsheets' own mark for text).
"""

from __future__ import annotations

import csv
import io
import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.core.export import _check_fills, check_output, write_atomically
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.output_set import Outputs
from mocapfill_gui.core.take import Take

log = logging.getLogger(__name__)
TRC_UNITS = {"mm": "mm", "cm": "cm", "m": "m"}
_BREAKING = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")
FORMULA_START = ("=", "+", "-", "@")


def text_label(name: str) -> str:
    """``name`` with every control and line-breaking character as a visible escape."""
    return _BREAKING.sub(lambda m: f"\\x{ord(m.group()):02x}" if ord(m.group()) < 0x100 else
                         f"\\u{ord(m.group()):04x}", name)  # fmt: skip


def csv_text_cell(text: str) -> str:
    """A text cell a spreadsheet shows as text: a leading ``'`` where it would start a formula."""
    return f"'{text}" if text.startswith(FORMULA_START) else text


@dataclass
class TextExport:
    path: Path
    markers: int
    frames: int
    fills: int
    samples: int


def filled_positions(take: Take, fills: Mapping[Gap, np.ndarray], markers: Sequence[int]) -> np.ndarray:
    """(frames, len(markers), 3) positions of ``markers`` with ``fills`` put in."""
    _check_fills(take, fills)
    pos = take.positions[:, list(markers)].copy()
    col = {m: j for j, m in enumerate(markers)}
    for g, values in fills.items():
        if g.marker in col:
            pos[g.start : g.stop, col[g.marker]] = values
    return pos


def _numbers(row: np.ndarray) -> list[str]:
    return ["" if not np.isfinite(v) else f"{v:.6f}" for v in row]


def trc_text(take: Take, pos: np.ndarray, names: Sequence[str]) -> str:
    n, m = pos.shape[:2]
    units = TRC_UNITS.get(take.units, "mm")
    rate = f"{take.rate:g}"
    out = io.StringIO()
    out.write(f"PathFileType\t4\t(X/Y/Z)\t{text_label(take.path.stem)}.trc\n")
    out.write("DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n")
    out.write(f"{rate}\t{rate}\t{n}\t{m}\t{units}\t{rate}\t{take.first_frame}\t{n}\n")
    out.write("Frame#\tTime\t" + "\t".join(f"{name}\t\t" for name in names).rstrip("\t") + "\n")
    out.write("\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, m + 1)) + "\n")
    out.write("\n")
    flat = pos.reshape(n, 3 * m)
    for i in range(n):
        cells = [str(take.frame_number(i)), f"{i / take.rate:.6f}", *_numbers(flat[i])]
        out.write("\t".join(cells) + "\n")
    return out.getvalue()


def csv_text(take: Take, pos: np.ndarray, names: Sequence[str]) -> str:
    n, m = pos.shape[:2]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    unit = take.units if take.units in TRC_UNITS else "unknown units"
    header = [f"{name}_{axis} ({unit})" for name in names for axis in "xyz"]
    w.writerow(["frame", "index", "time_s"] + [csv_text_cell(cell) for cell in header])
    flat = pos.reshape(n, 3 * m)
    for i in range(n):
        w.writerow([take.frame_number(i), i, f"{i / take.rate:.6f}", *_numbers(flat[i])])
    return out.getvalue()


def _check_text(tmp: Path, out: Path, expected_rows: int, header_rows: int, columns: int, sep: str) -> None:
    """Re-read what was written: the row count and each row's width as intended (rows end in
    LF alone: the labels' own line breaks were escaped)."""
    lines = tmp.read_text(encoding="utf-8").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    data = lines[header_rows:]
    if len(data) != expected_rows or any(len(line.split(sep)) != columns for line in data):
        raise ExportError(out, "the written file does not read back as intended; nothing was written")


def _check_distinct(out: Path, names: list[str], given: list[str]) -> None:
    seen: dict[str, str] = {}
    for name, label in zip(names, given):
        if name in seen:
            raise ExportError(out, f"markers {text_label(seen[name])!r} and {text_label(label)!r} would get the same "
                                   f"name {name}; export one subject at a time, or rename one")  # fmt: skip
        seen[name] = label


def export_text(
    take: Take,
    fills: Mapping[Gap, np.ndarray],
    out_path: str | Path,
    kind: str,
    *,
    markers: Sequence[int] | None = None,
    names: Sequence[str] | None = None,
    overwrite: bool = False,
    outputs: Outputs | None = None,
) -> TextExport:
    """Write ``kind`` ("trc" or "csv") of ``markers`` (default: all) named ``names``.

    Only fills of the chosen markers are applied; the input is never touched. With ``outputs``
    the file is staged there, published with the command's other outputs.
    """
    if kind not in ("trc", "csv"):
        raise ValueError(f"unknown text export {kind!r}")
    out = check_output(out_path, take.path, overwrite)
    markers = list(range(take.n_markers)) if markers is None else list(markers)
    given = list(take.display_labels[m] for m in markers) if names is None else list(names)
    names = [text_label(n) for n in given]
    if not markers:
        raise ExportError(out, "the take has no markers to write")
    _check_distinct(out, names, given)
    pos = filled_positions(take, fills, markers)
    used = {g: v for g, v in fills.items() if g.marker in set(markers)}
    if kind == "trc":
        text, header, cols, sep = trc_text(take, pos, names), 6, 2 + 3 * len(markers), "\t"
    else:
        text, header, cols, sep = csv_text(take, pos, names), 1, 3 + 3 * len(markers), ","
    check = lambda tmp: _check_text(tmp, out, take.n_frames, header, cols, sep)  # noqa: E731
    write_atomically(out, text.encode("utf-8"), verify=check, overwrite=overwrite, outputs=outputs)
    samples = sum(g.frames for g in used)
    log.info("exported %s of %s (%d markers, %d fills) to %s", kind, take.path, len(markers), len(used), out)
    return TextExport(out, len(markers), take.n_frames, len(used), samples)
