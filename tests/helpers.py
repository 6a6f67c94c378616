"""Test helpers: cut gaps into a real take by rewriting its samples as missing, compose a
two-actor take, write a points-only take, run the ``mocapfill`` command in this process."""

from __future__ import annotations

import contextlib
import io
import logging
import subprocess
from pathlib import Path

import numpy as np

from mocapfill_gui.core import c3d_format as fmt
from mocapfill_gui.core.take import Take


def write_points(path: Path, pos: np.ndarray, labels: list[str], rate: float) -> Path:
    """A points-only C3D of ``pos`` (frames, markers, 3; NaN missing), any length: ezc3d clamps the
    header's frame count, so beyond 65,535 frames POINT:LONG_FRAMES says the rest."""
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    if len(pos) > 65535:
        c.add_parameter("POINT", "LONG_FRAMES", [float(len(pos))])
    data = np.ones((4, len(labels), len(pos)))
    data[:3] = np.nan_to_num(pos.transpose(2, 1, 0), nan=0.0)
    data[:3, np.isnan(pos).any(axis=2).T] = np.nan
    c["data"]["points"] = data
    c.write(str(path))
    return path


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


ARM = {"L": ["LELB", "LFRM", "LWRA", "LWRB", "LFIN"], "R": ["RELB", "RFRM", "RWRA", "RWRB", "RFIN"]}


def _cmu_columns(take: Take) -> np.ndarray:
    from mocapfill_gui.core.skeleton import CMU_MARKERS

    return take.positions[:, [take.canonical.index(m) for m in CMU_MARKERS]]


def compose_two_actors(a: Take, b: Take, out: Path, frames: int = 1200, first_frame: int = 100):
    """A take of two actors: ``a`` as Ben, ``b`` as Anna turned to face him and moved so that
    Anna's right hand meets Ben's left at the middle frame; both arms are hidden where they cross.

    Written with ezc3d (``Ben:``/``Anna:`` labels, a SUBJECTS group). Returns (path, hidden, truth) with
    hidden = {"Ben": (start, stop), "Anna": (start, stop)} as 0-based frame indices and truth the
    (frames, 82, 3) positions before the arms were hidden.
    """
    import ezc3d

    from mocapfill_gui.core.skeleton import CMU_MARKERS

    pa, pb = _cmu_columns(a)[:frames], _cmu_columns(b)[:frames]
    n = min(len(pa), len(pb))
    pa, pb = pa[:n].copy(), pb[:n].copy()
    col = {m: i for i, m in enumerate(CMU_MARKERS)}
    t0 = n // 2
    ok = np.isfinite(pa[:, col["LWRA"]]).all(axis=1) & np.isfinite(pb[:, col["RWRA"]]).all(axis=1)
    t0 = int(np.flatnonzero(ok)[np.argmin(np.abs(np.flatnonzero(ok) - t0))])
    turn = np.array([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]])  # half a turn about the vertical
    pb = pb @ turn.T
    shift = pa[t0, col["LWRA"]] - pb[t0, col["RWRA"]] + np.array([60.0, 40.0, 0.0])
    shift[2] = 0.0  # both stay on the floor
    pb += shift
    d = np.linalg.norm(pa[:, col["LWRA"]] - pb[:, col["RWRA"]], axis=1)
    near = np.nan_to_num(d, nan=np.inf) < 350.0
    lo, hi = t0, t0 + 1
    while lo > max(0, t0 - 60) and near[lo - 1]:
        lo -= 1
    while hi < min(n, t0 + 60) and near[hi]:
        hi += 1
    lo, hi = min(lo, t0 - 24), max(hi, t0 + 24)  # at least 0.4 s
    truth = np.concatenate([pa, pb], axis=1)
    pa[lo:hi, [col[m] for m in ARM["L"]]] = np.nan
    pb[lo:hi, [col[m] for m in ARM["R"]]] = np.nan
    labels = [f"Ben:{m}" for m in CMU_MARKERS] + [f"Anna:{m}" for m in CMU_MARKERS]
    pts = np.concatenate([pa, pb], axis=1)  # (n, 82, 3)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(a.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c.add_parameter("SUBJECTS", "USED", [2])
    c.add_parameter("SUBJECTS", "USES_PREFIXES", [1])
    c.add_parameter("SUBJECTS", "NAMES", ["Ben", "Anna"])
    c.add_parameter("SUBJECTS", "LABEL_PREFIXES", ["Ben:", "Anna:"])
    c.add_parameter("TRIAL", "ACTUAL_START_FIELD", [first_frame, 0])
    c.add_parameter("TRIAL", "ACTUAL_END_FIELD", [first_frame + n - 1, 0])
    data = np.ones((4, pts.shape[1], n))
    data[:3] = np.transpose(pts, (2, 1, 0))
    c["data"]["points"] = data
    c["header"]["points"]["first_frame"] = first_frame - 1  # ezc3d counts from 0, the file from 1
    c.write(str(out))
    return out, {"Ben": (lo, hi), "Anna": (lo, hi)}, truth


def run_cli(*args) -> subprocess.CompletedProcess:
    """``mocapfill ARGS`` run in this process, as ``mocapfill_gui.cli.main.main(argv)``: its exit
    status and what it printed, like ``subprocess.run(..., capture_output=True, text=True)`` but
    without an interpreter start and its imports per call. For the command's checks, messages and
    outputs; a test of the entry point itself (``python -m``, the installed script) runs a process.
    Output streams are not terminals here, as in a pipe."""
    from mocapfill_gui.cli.main import main

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    logger = logging.getLogger("mocapfill_gui")
    handlers, level = list(logger.handlers), logger.level
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse: a usage error (2), --help or --version (0)
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                if not isinstance(e.code, (int, type(None))):
                    print(e.code, file=err)
    finally:
        for h in logger.handlers:  # the command's log set-up goes with it
            if h not in handlers:
                logger.removeHandler(h)
                h.close()
        logger.setLevel(level)
    return subprocess.CompletedProcess(["mocapfill", *argv], int(code or 0), out.getvalue(), err.getvalue())


def write_with_faults(take: Take, out: Path, frames: int = 810) -> tuple[Path, dict, np.ndarray]:
    """A copy of ``take`` (its first ``frames``) with one fault of each kind the check finds, written
    with ezc3d: LWRA and LWRB swapped over frames 200-260, a 3-frame spike of 60 mm on RKNE at
    500, and RFHD's frames 600-690 moved under a new unlabelled label ``*7`` (RFHD missing there).

    Returns (path, faults, truth): faults maps "swap", "spike", "fragment" to (markers, start, stop)
    with 0-based frames (markers as numbered in the written file), truth the clean positions of the
    written file's markers (``*7`` all missing)."""
    import ezc3d

    n = min(frames, take.n_frames)
    clean = take.positions[:n].copy()
    labels = list(take.labels)
    col = {c: i for i, c in enumerate(take.canonical)}
    pos = np.concatenate([clean, np.full((n, 1, 3), np.nan)], axis=1)
    truth = pos.copy()
    frag = pos.shape[1] - 1
    a, b = col["LWRA"], col["LWRB"]
    pos[200:260, [a, b]] = clean[200:260, [b, a]]
    pos[500:503, col["RKNE"]] += np.array([36.0, -40.0, 28.0])  # 60 mm
    pos[600:690, frag] = clean[600:690, col["RFHD"]]
    pos[600:690, col["RFHD"]] = np.nan
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(take.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels + ["*7"]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    data = np.ones((4, pos.shape[1], n))
    data[:3] = np.transpose(pos, (2, 1, 0))
    c["data"]["points"] = data
    c.write(str(out))
    faults = {
        "swap": ((min(a, b), max(a, b)), 200, 260),
        "spike": ((col["RKNE"],), 500, 503),
        "fragment": ((frag, col["RFHD"]), 600, 690),
    }
    return out, faults, truth
