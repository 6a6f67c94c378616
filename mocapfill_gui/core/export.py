"""Write a cleaned take by patching the original file's bytes, atomically.

Only the samples of the given fills change (coordinates, residual 0, camera mask cleared), and
those the take's accepted fixes edit (``core.edits``: moved samples keep their recorded bytes, cut
ones are written missing); every other byte of the file -- other points, analog channels, force
plates, events, unknown parameter groups -- is copied as it was. The result is re-read and checked before it is
renamed into place, and a failure at any step leaves no output file behind.
"""

from __future__ import annotations

import hashlib
import logging
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.edits import patch_edit_bytes
from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.core.files import may_write
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.output_set import Outputs
from mocapfill_gui.core.regular_files import NotRegularFile, read_regular
from mocapfill_gui.core.take import Take

log = logging.getLogger(__name__)


@dataclass
class ExportReport:
    path: Path
    gaps: int
    samples: int
    edited: int = 0  # samples the take's fixes changed (swapped, relabelled or cut)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def _check_fills(take: Take, fills: Mapping[Gap, np.ndarray]) -> None:
    for gap, values in fills.items():
        if not (0 <= gap.marker < take.n_markers and 0 <= gap.start < gap.stop <= take.n_frames):
            raise ExportError(take.path, f"fill {gap.key} lies outside the take")
        v = np.asarray(values)
        if v.shape != (gap.frames, 3) or not np.isfinite(v).all():
            raise ExportError(
                take.path, f"fill for {take.labels[gap.marker]} {gap.start}-{gap.stop} has invalid values"
            )
        if not np.isnan(take.positions[gap.start : gap.stop, gap.marker]).all():
            raise ExportError(
                take.path, f"fill for {take.labels[gap.marker]} {gap.start}-{gap.stop} would overwrite recorded samples"
            )


def patch_bytes(take: Take, data: bytearray, fills: Mapping[Gap, np.ndarray]) -> int:
    """Write the fills into ``data`` (the file's bytes) in place; returns samples written."""
    lay = take.layout
    buf = np.frombuffer(data, dtype=np.uint8)
    width = 4 * lay.word
    written = 0
    for gap, values in fills.items():
        frames = np.arange(gap.start, gap.stop)
        offsets = fmt.sample_offsets(lay, frames, gap.marker)
        try:
            encoded = fmt.encode_samples(lay, values)
        except fmt.FormatProblem as e:
            raise ExportError(take.path, f"{take.labels[gap.marker]} {gap.start}-{gap.stop}: {e}") from None
        buf[offsets[:, None] + np.arange(width)] = encoded
        written += gap.frames
    return written


def _verify(take: Take, tmp: Path, data: bytes, fills: Mapping[Gap, np.ndarray]) -> None:
    """Re-read the written file: its bytes as intended, and the filled samples decoding as intended.

    The points are decoded with the input's own layout (parsed under the guard when the take
    was opened; the header and parameters are copied unchanged), so nothing here parses the
    file afresh outside the guard.
    """
    if tmp.read_bytes() != data:
        raise ExportError(tmp, "written file does not read back byte for byte; nothing was written")
    back, back_res, back_cam = fmt.read_points(tmp, take.layout)
    expected = take.positions.copy()
    res, cam = take.residuals.copy(), take.camera_masks.copy()
    for gap, values in fills.items():
        expected[gap.start : gap.stop, gap.marker] = values
        res[gap.start : gap.stop, gap.marker], cam[gap.start : gap.stop, gap.marker] = 0, 0
    if not (np.array_equal(back_res, res) and np.array_equal(back_cam, cam)):  # fixes moved them with the samples
        raise ExportError(
            tmp, "written file's residuals or camera masks do not read back as intended; nothing was written"
        )
    if back.shape != expected.shape:
        raise ExportError(tmp, "written file does not read back with the same shape")
    tol = (
        1e-3 * max(1.0, float(np.abs(expected[np.isfinite(expected)]).max(initial=0)))
        if take.layout.is_float
        else abs(take.layout.scale)
    )
    same_nan = np.array_equal(np.isnan(back), np.isnan(expected))
    close = np.allclose(back, expected, atol=tol, rtol=0, equal_nan=True)
    if not (same_nan and close):
        raise ExportError(tmp, "written file does not read back as intended; nothing was written")


def check_output(out_path: str | Path, input_path: Path, overwrite: bool) -> Path:
    """The output's absolute path, refused when it is a folder, its folder is missing, is a file
    or cannot be written (marked read-only counts, even for root), or it exists (the input
    above all) and ``overwrite`` is not set."""
    out = Path(out_path).expanduser().absolute()
    if out.is_dir():
        raise ExportError(out, "is a folder; give the output file's name")
    check_folder(out.parent, out, writable=False)
    if out.exists() and not overwrite:
        what = "is the input take" if _same_file(out, input_path) else "already exists"
        raise ExportError(out, f"{what}; refusing to overwrite it without --overwrite")
    check_folder(out.parent, out)
    return out


def check_folder(folder: Path, out: Path, writable: bool = True) -> None:
    """The folder an output goes into: there, a folder, and writable (else an ``ExportError``)."""
    if not folder.exists():
        raise ExportError(out, f"folder {folder} does not exist")
    if not folder.is_dir():
        raise ExportError(out, f"{folder} is a file, not a folder")
    if writable and not may_write(folder):
        raise ExportError(out, f"folder {folder} cannot be written (permission denied, or marked read-only)")


def write_atomically(out: Path, data: bytes, verify: Callable[[Path], None] | None = None, *,
                     overwrite: bool = True, outputs: Outputs | None = None) -> None:  # fmt: skip
    """Write ``data`` to a temporary beside ``out``, ``verify(temporary)``, then publish it: replacing
    ``out`` only with ``overwrite``, else creating it exclusively (a file another program wrote
    meanwhile is never replaced). Any failure leaves no output and no temporary behind. A new
    file gets the user's umask, a replaced one keeps its permissions. With ``outputs``, the file
    is only staged there, to be published with the command's other outputs."""
    if outputs is not None:
        outputs.add(out, data, verify, overwrite=overwrite)
        return
    with Outputs() as alone:
        alone.add(out, data, verify, overwrite=overwrite)
        alone.publish()


def export_take(take: Take, fills: Mapping[Gap, np.ndarray], out_path: str | Path, *, overwrite: bool = False,
                outputs: Outputs | None = None) -> ExportReport:  # fmt: skip
    """Write ``take`` with ``fills`` applied to ``out_path``; the input is never modified unless
    ``out_path`` is the input and ``overwrite`` is set. Without ``overwrite`` the output is
    created exclusively: a file another process wrote meanwhile is never replaced. With
    ``outputs`` the file is staged there, published with the command's other outputs."""
    out = check_output(out_path, take.path, overwrite)
    _check_fills(take, fills)
    try:
        data = bytearray(read_regular(take.path, max(take.layout.file_size, 0)))
    except NotRegularFile:
        raise ExportError(
            take.path, "the file changed on disk since it was opened; open it again before exporting"
        ) from None
    except OSError as e:
        raise ExportError(take.path, f"cannot read the input again: {e.strerror}") from None
    if take.sha256 and hashlib.sha256(data).hexdigest() != take.sha256:
        raise ExportError(take.path, "the file changed on disk since it was opened; open it again before exporting")
    try:
        edited = patch_edit_bytes(take.layout, data, take.edits)
    except ValueError as e:
        raise ExportError(take.path, f"a fix does not fit the file: {e}") from None
    samples = patch_bytes(take, data, fills)
    write_atomically(out, bytes(data), verify=lambda tmp: _verify(take, tmp, bytes(data), fills),
                     overwrite=overwrite, outputs=outputs)  # fmt: skip
    log.info(
        "exported %d fills (%d samples), %d fixed samples of %s to %s", len(fills), samples, edited, take.path, out
    )
    return ExportReport(out, len(fills), samples, edited)


__all__ = ["ExportReport", "check_folder", "check_output", "export_take", "patch_bytes", "write_atomically"]
