"""Reading a candidate's saved arrays without trusting them.

A sidecar may be damaged, foreign or hostile: a 1.5 MB ``.npz`` can expand to gigabytes, and
values of the wrong length would be exported as a fill. So every member's header is read first
(its dtype and shape checked against the gap it claims to fill, its size bounded) and only then
the data; a candidate that fails is dropped with the reason, never half-restored.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np

from mocapfill_gui.core.gaps import Gap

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
    }.get(name, False)


def read_candidate_arrays(path: Path, gap: Gap, n_markers: int) -> dict[str, np.ndarray]:
    """The arrays of a candidate file for ``gap``; ValueError saying what does not fit."""
    out: dict[str, np.ndarray] = {}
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
                if not _expected(name, gap.frames, n_markers, tuple(shape)):
                    raise ValueError(f"member {name} has shape {tuple(shape)}, which does not fit a "
                                     f"{gap.frames}-frame gap")  # fmt: skip
                size = int(np.prod(shape)) * dtype.itemsize
                if info.file_size > size + 4096:
                    raise ValueError(f"member {name} is {info.file_size} bytes, more than its shape holds")
            with z.open(info) as f:
                out[name] = np.lib.format.read_array(f, allow_pickle=False)
    values = out.get("values")
    if values is None:
        raise ValueError("no fill values")
    if values.dtype.kind != "f" or not np.isfinite(values).all():
        raise ValueError("the fill values are not finite numbers")
    return out
