"""Hand-made C3D files for the bad-file tests: exactly the bytes a damaged or hostile file has.

``craft(groups, ...)`` writes an Intel-format file: header, a parameter section holding the given
groups and parameters (any type and dimensions, even nonsensical ones), and optional raw data.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

Param = tuple[int, tuple[int, ...], bytes]  # (type: -1 char, 1 byte, 2 int16, 4 float), dims, data


def _record(name: str, gid: int, body: bytes) -> bytes:
    n = name.encode("latin-1")
    head = struct.pack("<bb", len(n), gid) + n
    return head + struct.pack("<h", len(body) + 2) + body


def param(ptype: int, dims: tuple[int, ...], data: bytes) -> Param:
    return (ptype, dims, data)


def floats(*v: float) -> Param:
    return (4, (len(v),) if len(v) != 1 else (), np.asarray(v, "<f4").tobytes())


def ints(*v: int) -> Param:
    return (2, (len(v),) if len(v) != 1 else (), np.asarray(v, "<i2").tobytes())


def craft(
    path: Path,
    groups: dict[str, dict[str, Param]],
    *,
    n_points: int = 0,
    frames: tuple[int, int] = (1, 1),
    rate: float = 100.0,
    scale: float = -1.0,
    data: bytes = b"",
) -> Path:
    recs = b""
    for gi, (gname, params) in enumerate(groups.items(), start=1):
        recs += _record(gname, -gi, b"\x00")
        for pname, (ptype, dims, raw) in params.items():
            body = struct.pack("<bB", ptype, len(dims)) + bytes(dims) + raw + b"\x00"
            recs += _record(pname, gi, body)
    recs += b"\x00\x00"  # end of the parameter records
    blocks = max(1, -(-(4 + len(recs)) // 512))
    section = (bytes([0, 0, blocks, 84]) + recs).ljust(blocks * 512, b"\x00")
    data_start = 2 + blocks
    header = bytearray(512)
    header[0], header[1] = 2, 0x50
    struct.pack_into("<hhhhh", header, 2, n_points, 0, frames[0], frames[1], 0)
    struct.pack_into("<f", header, 12, scale)
    struct.pack_into("<h", header, 16, data_start)
    struct.pack_into("<f", header, 20, rate)
    path.write_bytes(bytes(header) + section + data)
    return path
