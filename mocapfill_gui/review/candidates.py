"""Reading a candidate's saved arrays without trusting them.

A sidecar may be damaged, foreign or hostile: a 1.5 MB ``.npz`` can expand to gigabytes, and
values of the wrong length would be exported as a fill. So every member's header is read first
(its dtype and shape checked against the gap it claims to fill, its size bounded) and only then
the data; a candidate that fails is dropped with the reason, never half-restored. Pose blocks
(the neighbour poses of one solve, shared by the candidates of its gaps) are read the same way.
A fill's local-test evidence is only shown, never exported: when it does not fit the take, the
fill is restored without it.
"""

from __future__ import annotations

import logging
import re
import zipfile
from pathlib import Path

import numpy as np

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.regular_files import entry_problem
from mocapfill_gui.engine.api import EVIDENCE_MAX_TESTS, Evidence, LocalTest
from mocapfill_gui.engine.ranges.error_range import FillRange

log = logging.getLogger(__name__)

CANDIDATE_ID = re.compile(r"[0-9a-f]{16}")
MAX_NEIGHBOURS = 512


def _expected(name: str, frames: int, n_markers: int, shape: tuple[int, ...]) -> bool:
    """Whether ``shape`` is what the member ``name`` of a candidate of ``frames`` frames can be."""
    k_ok = len(shape) >= 2 and 0 < shape[1] <= MAX_NEIGHBOURS
    return {
        "values": shape == (frames, 3),
        "frame_cost": shape == (frames,),
        "nb_start": shape == (),
        "nb_sources": len(shape) == 1 and shape[0] <= 100_000,
        "nb_take_index": len(shape) == 2 and shape[0] == frames and k_ok,
        "nb_frame": len(shape) == 2 and shape[0] == frames and k_ok,
        "nb_weight": len(shape) == 2 and shape[0] == frames and k_ok,
        "nb_poses": len(shape) == 4 and shape[0] == frames and k_ok and shape[2] <= n_markers and shape[3] == 3,
        "nb_block": shape == (),  # the key of the pose block (``read_pose_block``) this trace is a window on
        # the local tests behind its quality (``evidence``): no stretch longer than the gap
        "ev_bounds": len(shape) == 2 and shape[0] <= EVIDENCE_MAX_TESTS and shape[1] == 2,
        "ev_error": len(shape) == 1 and shape[0] <= EVIDENCE_MAX_TESTS,
        "ev_values": len(shape) == 2 and shape[0] <= EVIDENCE_MAX_TESTS * frames and shape[1] == 3,
    }.get(name, False)


def _block_expected(name: str, n_frames: int, n_markers: int, shape: tuple[int, ...]) -> bool:
    """Members of a pose block file: ``start`` and ``poses`` (n, k, M, 3) within the take."""
    if name == "start":
        return shape == ()
    if name == "poses":
        return (
            len(shape) == 4
            and 0 < shape[0] <= n_frames
            and 0 < shape[1] <= MAX_NEIGHBOURS
            and shape[2] <= n_markers
            and shape[3] == 3
        )
    return False


def _read_members(path: Path, fits, what: str) -> dict[str, np.ndarray]:
    """Every member of an ``.npz``, each header checked by ``fits(name, shape)`` before its data is read."""
    out: dict[str, np.ndarray] = {}
    problem = entry_problem(path)  # a named pipe in the review folder must not hang the take's opening
    if problem is not None:
        raise ValueError(problem)
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            name = info.filename.removesuffix(".npy")
            with z.open(info) as f:
                version = np.lib.format.read_magic(f)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(f)  # the header only
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                else:
                    raise ValueError(f"member {name} has an unknown .npy version {version}")
                if dtype.hasobject:
                    raise ValueError(f"member {name} holds Python objects")
                if not fits(name, tuple(shape)):
                    raise ValueError(f"member {name} has shape {tuple(shape)}, which does not fit {what}")
                size = int(np.prod(shape)) * dtype.itemsize
                if info.file_size > size + 4096:
                    raise ValueError(f"member {name} is {info.file_size} bytes, more than its shape holds")
            with z.open(info) as f:
                out[name] = np.lib.format.read_array(f, allow_pickle=False)
    return out


def read_pose_block(path: Path, n_frames: int, n_markers: int) -> tuple[int, np.ndarray]:
    """(start frame, poses) of a saved pose block; ValueError saying what does not fit."""
    out = _read_members(path, lambda n, s: _block_expected(n, n_frames, n_markers, s), "a pose block of this take")
    if "start" not in out or "poses" not in out:
        raise ValueError("not a pose block (start or poses missing)")
    start, poses = int(out["start"]), out["poses"]
    if poses.dtype.kind != "f" or not 0 <= start <= n_frames - poses.shape[0]:
        raise ValueError(f"the pose block (frames {start}.., {poses.dtype}) does not lie within the take")
    return start, poses


def read_candidate_arrays(path: Path, gap: Gap, n_markers: int) -> dict[str, np.ndarray]:
    """The arrays of a candidate file for ``gap``; ValueError saying what does not fit."""
    out = _read_members(path, lambda n, s: _expected(n, gap.frames, n_markers, s), f"a {gap.frames}-frame gap")
    block = out.get("nb_block")
    if block is not None and (block.dtype.kind != "U" or not CANDIDATE_ID.fullmatch(str(block))):
        raise ValueError("the neighbour poses are named by a key that is not one")
    values = out.get("values")
    if values is None:
        raise ValueError("no fill values")
    if values.dtype.kind != "f" or not np.isfinite(values).all():
        raise ValueError("the fill values are not finite numbers")
    return out


def evidence_arrays(ev: Evidence, gap: Gap) -> dict[str, np.ndarray]:
    """A fill's local tests as candidate-file members (none when it has no test)."""
    tests = [t for t in ev.tests if 0 < t.stop - t.start <= gap.frames][:EVIDENCE_MAX_TESTS]
    if not tests:
        return {}
    return {
        "ev_bounds": np.array([(t.start, t.stop) for t in tests], dtype=np.int64),
        "ev_error": np.array([t.error for t in tests], dtype=np.float64),
        "ev_values": np.concatenate([np.asarray(t.values, np.float32) for t in tests]),
    }


def evidence_record(ev: Evidence, gap: Gap) -> dict:
    """What the JSON keeps of a fill's evidence: whose tests, the note, each test's placement."""
    tests = [t for t in ev.tests if 0 < t.stop - t.start <= gap.frames][:EVIDENCE_MAX_TESTS]
    return {"method": ev.method, "note": ev.note, "where": [t.where for t in tests]}


def read_evidence(rec, arrays: dict[str, np.ndarray], n_frames: int) -> Evidence | None:
    """The evidence saved with a candidate, or None (an older autosave, or one that does not fit)."""
    if not isinstance(rec, dict) or not isinstance(rec.get("method"), str) or not isinstance(rec.get("note", ""), str):
        return None
    where = rec.get("where", [])
    bounds, errors, values = (arrays.get(k) for k in ("ev_bounds", "ev_error", "ev_values"))
    if bounds is None or errors is None or values is None:
        return Evidence(rec["method"], (), str(rec.get("note", "")))
    n = bounds.shape[0]
    lengths = bounds[:, 1] - bounds[:, 0] if n else np.zeros(0, dtype=np.int64)
    ok = (
        bounds.dtype.kind == "i"
        and errors.shape == (n,)
        and values.dtype.kind == "f"
        and bool((bounds[:, 0] >= 0).all() and (bounds[:, 1] <= n_frames).all() and (lengths > 0).all())
        and int(lengths.sum()) == values.shape[0]
        and bool(np.isfinite(values).all() and np.isfinite(errors).all() and (errors >= 0).all())
        and isinstance(where, list)
        and len(where) == n
        and all(isinstance(w, str) for w in where)
    )
    if not ok:
        raise ValueError("the local tests saved with it do not fit the take")
    cuts = np.cumsum(lengths)[:-1]
    tests = tuple(
        LocalTest(int(a), int(b), v.astype(np.float32), float(e), w)
        for (a, b), v, e, w in zip(bounds, np.split(values, cuts), errors, where)
    )
    return Evidence(rec["method"], tests, str(rec.get("note", "")))


def saved_range(rec: dict, path: Path) -> FillRange | None:
    """The range a saved fill was stated with; a review saved before ranges has none (shown as
    the estimate alone), a damaged one is dropped and the fill kept."""
    if rec.get("error_range") is None:
        return None
    got = FillRange.from_dict(rec["error_range"])
    if got is None:
        log.warning(
            "%s: the error range of gap %s is damaged; the fill is restored without it", path, rec.get("candidate")
        )
    return got
