"""A take: marker trajectories of one C3D file, read through a guard that bounds time and memory.

The file is parsed in a child process whose memory the parent watches and which it ends after
a time-out (``core.loading``), so a file crafted (or corrupted) to make a parser run away can
cost the technician an error message but never the application or the machine.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.edits import SampleEdit, apply_edits
from mocapfill_gui.core.errors import TakeError, TruncatedTake
from mocapfill_gui.core.loading.guard import load_in_child
from mocapfill_gui.core.regular_files import entry_problem, open_regular
from mocapfill_gui.core.subjects import display_names, subject_names, subjects_of

log = logging.getLogger(__name__)
UNITS = {"mm": "mm", "m": "m", "cm": "cm", "millimeters": "mm", "meters": "m", "centimeters": "cm"}
DEFAULT_TIMEOUT_S = 30.0


@dataclass
class Take:
    path: Path
    labels: list[str]  # as in the file, e.g. "Male:LFHD"
    canonical: list[str]  # after the last ':', e.g. "LFHD"
    rate: float
    first_frame: int  # file's number of frame index 0
    units: str
    positions: np.ndarray  # (frames, markers, 3) float64, NaN where missing
    residuals: np.ndarray  # (frames, markers) float32, -1 where missing
    camera_masks: np.ndarray  # (frames, markers) uint8, bit i = camera i + 1
    layout: fmt.Layout  # the parsed file, kept for export
    sha256: str = ""  # of the file's bytes when read; export checks the file has not changed
    subjects: list[str] = field(default_factory=list)  # per marker: the actor it belongs to, "" for none
    # fixes applied to the recorded samples (swaps, cuts, relabels: ``edited``);
    # the arrays above hold their result, and an export writes them into the file with the fills
    edits: tuple[SampleEdit, ...] = ()

    @property
    def subject_of(self) -> list[str]:
        """The subject of every marker (all "" for a take read before subjects were known)."""
        return self.subjects if len(self.subjects) == self.n_markers else [""] * self.n_markers

    @property
    def subject_names(self) -> list[str]:
        return subject_names(self.subject_of)

    @property
    def multi_subject(self) -> bool:
        return len([s for s in self.subject_names if s]) > 1

    @property
    def display_labels(self) -> list[str]:
        """How the technician knows each marker: ``Ben:LWRA`` where actors share the take, else ``LWRA``."""
        return display_names(self.canonical, self.subject_of)

    def frame_number(self, index: int) -> int:
        """The file's own number of frame ``index`` (0-based), as Nexus and QTM show it."""
        return self.first_frame + int(index)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_markers(self) -> int:
        return int(self.positions.shape[1])

    @property
    def duration(self) -> float:
        return self.n_frames / self.rate

    def edited(self, edits: Iterable[SampleEdit]) -> Take:
        """This take with ``edits`` applied to its samples; the file is not touched.

        The result keeps the file's path, layout and checksum, so exporting it patches the original
        file's bytes with every edit and fill (``core.export``). Only a take as read takes edits:
        each edit's source is then the file's own sample."""
        edits = tuple(edits)
        if not edits:
            return self
        if self.edits:
            raise ValueError("edit a take as read from its file (this one carries edits already)")
        pos, res, cam = apply_edits(self.positions, self.residuals, self.camera_masks, edits)
        return replace(self, positions=pos, residuals=res, camera_masks=cam, edits=edits)

    @property
    def n_analog_channels(self) -> int:
        used = self.layout.param("ANALOG", "USED")
        return int(used.ravel()[0]) if isinstance(used, np.ndarray) and used.size else 0


def canonical_label(label: str) -> str:
    return label.rsplit(":", 1)[-1].strip()


def _units(lay: fmt.Layout) -> str:
    u = lay.param("POINT", "UNITS", "")
    u = (u[0] if isinstance(u, list) and u else u) or ""
    u = str(u).strip()
    return UNITS.get(u.lower(), u or "unknown")


def parse_take(path: Path) -> Take:
    """Parse in this process; ``load_take`` is the guarded way in."""
    try:
        lay = fmt.read_layout(path)
        labels = fmt.point_labels(lay) if lay.n_points else []
        pos, res, cams = (
            fmt.read_points(path, lay)
            if lay.n_points
            else (
                np.zeros((lay.n_frames, 0, 3)),
                np.zeros((lay.n_frames, 0), np.float32),
                np.zeros((lay.n_frames, 0), np.uint8),
            )
        )
    except fmt.FormatProblem as e:
        raise TakeError(path, str(e)) from None
    canonical = [canonical_label(s) for s in labels]
    subjects = subjects_of(
        labels,
        lay.param("SUBJECTS", "NAMES"),
        lay.param("SUBJECTS", "LABEL_PREFIXES"),
        _flag(lay.param("SUBJECTS", "USES_PREFIXES")),
    )
    sha = file_sha256(path)
    return Take(path, labels, canonical, lay.rate, lay.first_frame, _units(lay), pos, res, cams, lay, sha, subjects)


def _flag(value) -> bool | None:
    if isinstance(value, np.ndarray) and value.size:
        return bool(value.ravel()[0])
    return None


def file_sha256(path: Path) -> str:
    """Of a regular file (``NotRegularFile``, an ``OSError``, for a pipe or a device: never waits on one)."""
    h = hashlib.sha256()
    with os.fdopen(open_regular(path), "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def check_path(path: Path) -> None:
    """A regular file that can be read and is not empty; else a ``TakeError`` saying what it is
    (a folder, a named pipe, a link to a drive that is not there, ...). Opens nothing."""
    problem = entry_problem(path)
    if problem is not None:
        raise TakeError(path, problem.replace("not a regular file", "not a C3D file"))
    if path.stat().st_size == 0:
        raise TakeError(path, "file is empty")


def refuse_truncated(take: Take, accept: bool = False) -> Take:
    """The take, unless its file holds fewer frames than it states and ``accept`` is not set:
    then a ``TruncatedTake`` (a cut copy is refused rather than read short)."""
    if take.layout.truncation and not accept:
        raise TruncatedTake(take.path, take.layout.truncation, take.n_frames)
    return take


def load_take(
    path: str | Path, timeout: float = DEFAULT_TIMEOUT_S, guarded: bool = True, *, accept_truncated: bool = False
) -> Take:
    """Read a take; every failure is a ``TakeError`` naming the file and the problem.

    A file cut short is refused (``TruncatedTake``) unless ``accept_truncated``: then its
    complete frames are read and ``layout.warnings`` says how many are missing."""
    path = Path(path).expanduser().absolute()
    check_path(path)
    if not guarded:
        return refuse_truncated(parse_take(path), accept_truncated)
    t0 = time.perf_counter()
    try:
        take = refuse_truncated(_guarded_load(path, timeout), accept_truncated)
    except TakeError as e:
        log.warning("cannot open %s", e)
        raise
    log.info(
        "opened %s: %d markers, %d frames at %g Hz in %.2f s",
        path,
        take.n_markers,
        take.n_frames,
        take.rate,
        time.perf_counter() - t0,
    )
    return take


def _guarded_load(path: Path, timeout: float) -> Take:
    return load_in_child(path, timeout)
