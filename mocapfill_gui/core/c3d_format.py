"""A bounded reader of the C3D layout: header, parameter section and the 3-D point block.

Why not just ezc3d: measured with ezc3d 1.7.2, a file cut in half loads without error,
corrupted parameter bytes can make it allocate memory without bound, and it keeps about
220 bytes per point sample (2.2 GB for 100 markers x 100,000 frames). This reader checks
every size against the file before it allocates, reads the points straight into numpy,
and records the byte offsets that the exporter patches in place.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

INTEL, DEC, MIPS = 84, 85, 86
PROCESSORS = {INTEL: "Intel", DEC: "DEC", MIPS: "MIPS"}


class FormatProblem(Exception):
    """The bytes are not a consistent C3D file; the message says what is wrong."""


@dataclass
class Parameter:
    name: str
    type: int  # -1 char, 1 byte, 2 int16, 4 float
    dims: tuple[int, ...]
    value: object  # str / list[str] for chars, numpy array otherwise
    description: str = ""


@dataclass
class Layout:
    """Where everything lives in the file; enough to patch samples without rewriting."""

    processor: int
    n_points: int
    analog_per_frame: int  # analog values stored after the points in each frame
    first_frame: int  # the file's frame number of frame index 0
    n_frames: int
    scale: float  # POINT:SCALE; negative means float storage
    rate: float
    data_offset: int  # byte offset of frame 0
    file_size: int
    parameters: dict[str, dict[str, Parameter]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    truncation: str = ""  # the file holds fewer frames than it states (and is read short): says so

    @property
    def is_float(self) -> bool:
        return self.scale < 0

    @property
    def word(self) -> int:
        return 4 if self.is_float else 2

    @property
    def frame_bytes(self) -> int:
        return (4 * self.n_points + self.analog_per_frame) * self.word

    def param(self, group: str, name: str, default=None):
        p = self.parameters.get(group, {}).get(name)
        return default if p is None else p.value


def int_dtype(proc: int) -> np.dtype:
    """The file's 16-bit integer word."""
    return _int_dtype(proc, "i2")


def _int_dtype(proc: int, kind: str) -> np.dtype:
    return np.dtype((">" if proc == MIPS else "<") + kind)


def decode_float(raw: bytes | np.ndarray, proc: int) -> np.ndarray:
    """Float32 values as the processor stored them, as IEEE float32."""
    buf = np.frombuffer(raw, dtype=np.uint8) if isinstance(raw, (bytes, bytearray, memoryview)) else raw
    if proc == MIPS:
        return buf.view(">f4").astype(np.float32)
    if proc == DEC:
        # VAX F-float: 16-bit halves swapped and an exponent bias two higher (value * 4).
        words = buf.view("<u2").reshape(-1, 2)[:, ::-1].copy()
        return words.view("<f4").ravel() / np.float32(4.0)
    return buf.view("<f4").astype(np.float32)


def encode_float(values: np.ndarray, proc: int) -> bytes:
    v = np.asarray(values, dtype=np.float32).ravel()
    if proc == MIPS:
        return v.astype(">f4").tobytes()
    if proc == DEC:
        words = (v * np.float32(4.0)).astype("<f4").view("<u2").reshape(-1, 2)[:, ::-1]
        return np.ascontiguousarray(words).tobytes()
    return v.astype("<f4").tobytes()


def _read_scalar_float(raw: bytes, proc: int) -> float:
    return float(decode_float(raw, proc)[0])


def _s8(b: int) -> int:
    return b - 256 if b > 127 else b


def parse_parameters(block: bytes, proc: int) -> dict[str, dict[str, Parameter]]:
    """Groups and parameters of the parameter section, bounded by the section's bytes."""
    i16 = _int_dtype(proc, "i2")
    groups: dict[int, str] = {}
    pending: list[tuple[int, Parameter]] = []
    pos = 4
    end = len(block)
    while pos + 2 <= end:
        nchars = _s8(block[pos])
        gid = _s8(block[pos + 1])
        if nchars == 0:
            break
        n = abs(nchars)
        name_end = pos + 2 + n
        if name_end + 2 > end:
            raise FormatProblem("parameter section ends inside a parameter name")
        name = block[pos + 2 : name_end].decode("latin-1").strip().upper()
        offset = int(np.frombuffer(block[name_end : name_end + 2], dtype=i16)[0])
        body = name_end + 2
        nxt = name_end + offset
        if gid < 0:
            groups[-gid] = name
        elif gid > 0:
            if body + 2 > end:
                raise FormatProblem(f"parameter {name} is cut off by the end of the parameter section")
            ptype = _s8(block[body])
            ndims = block[body + 1]
            if ptype not in (-1, 1, 2, 4):
                raise FormatProblem(f"parameter {name} has an invalid data type {ptype}")
            dims = tuple(block[body + 2 : body + 2 + ndims])
            if len(dims) != ndims:
                raise FormatProblem(f"parameter {name} is cut off by the end of the parameter section")
            count = int(np.prod(dims)) if ndims else 1
            data_start = body + 2 + ndims
            data_end = data_start + count * abs(ptype)
            if data_end > end:
                raise FormatProblem(
                    f"parameter {name} claims {count * abs(ptype)} bytes of data, more than the parameter section holds"
                )
            raw = block[data_start:data_end]
            desc = ""
            if data_end < end:
                dl = block[data_end]
                desc = block[data_end + 1 : data_end + 1 + dl].decode("latin-1", "replace")
            pending.append((gid, Parameter(name, ptype, dims, _param_value(raw, ptype, dims, proc), desc)))
        if offset == 0:
            break
        if nxt <= pos:
            raise FormatProblem(f"parameter section is corrupt: entry {name!r} points backwards")
        pos = nxt
    out: dict[str, dict[str, Parameter]] = {name: {} for name in groups.values()}
    for gid, p in pending:
        group = groups.get(gid)
        if group is None:
            raise FormatProblem(f"parameter {p.name} belongs to group {gid}, which the file does not define")
        out[group][p.name] = p
    return out


def _param_value(raw: bytes, ptype: int, dims: tuple[int, ...], proc: int):
    if ptype == -1:
        text = raw.decode("latin-1")
        if len(dims) <= 1:
            return text.rstrip()
        width = dims[0]
        if width == 0:  # no characters at all: no strings, however many the other dimensions claim
            return []
        return [text[i : i + width].rstrip() for i in range(0, len(text), width)]
    if ptype == 1:
        return np.frombuffer(raw, dtype=np.uint8).copy()
    if ptype == 2:
        return np.frombuffer(raw, dtype=_int_dtype(proc, "i2")).astype(np.int64)
    return decode_float(raw, proc).astype(np.float64)


def _first(value, default=None):
    if value is None:
        return default
    if isinstance(value, np.ndarray):
        return value.ravel()[0].item() if value.size else default
    if isinstance(value, list):
        return value[0] if value else default
    return value


def read_layout(path: Path) -> Layout:
    """Header and parameters, with every count cross-checked against the file's size."""
    size = path.stat().st_size
    if size < 512:
        raise FormatProblem(f"file is {size} bytes, too short for a C3D header (512 bytes)")
    with open(path, "rb") as f:
        header = f.read(512)
        if header[1] != 0x50:
            raise FormatProblem("not a C3D file (the header does not carry the C3D key 0x50)")
        pblock = header[0]
        if pblock < 2 or (pblock - 1) * 512 + 4 > size:
            raise FormatProblem(
                f"file is truncated or corrupt: the header points to a parameter section at block {pblock}, "
                f"beyond the file's {size} bytes"
            )
        f.seek((pblock - 1) * 512)
        first4 = f.read(4)
        nblocks, proc = first4[2], first4[3]
        if proc not in PROCESSORS:
            raise FormatProblem(f"unknown processor type {proc} in the parameter section")
        if nblocks == 0 or (pblock - 1 + nblocks) * 512 > size:
            raise FormatProblem(f"parameter section claims {nblocks} blocks, more than the file holds")
        f.seek((pblock - 1) * 512)
        block = f.read(nblocks * 512)
    u16 = _int_dtype(proc, "u2")
    words = np.frombuffer(header[:20], dtype=u16)
    h_points, h_analog, h_first, h_last = (int(v) for v in words[1:5])
    h_scale = _read_scalar_float(header[12:16], proc)
    h_data_start = int(words[8])
    h_rate = _read_scalar_float(header[20:24], proc)
    params = parse_parameters(block, proc)
    if "POINT" not in params and h_points:
        raise FormatProblem(f"the header announces {h_points} points but the parameter section has no POINT group")
    lay = Layout(proc, h_points, h_analog, h_first, 0, h_scale, h_rate, 0, size, params)
    used = _first(lay.param("POINT", "USED"), 0 if "POINT" not in params else None)
    if used is None:
        raise FormatProblem("POINT:USED is missing")
    used = int(used) & 0xFFFF
    if used != h_points:
        raise FormatProblem(f"header says {h_points} points but POINT:USED says {used}")
    scale = _first(lay.param("POINT", "SCALE"), h_scale)
    lay.scale = float(scale)
    if not np.isfinite(lay.scale) or (lay.scale == 0 and h_points):
        raise FormatProblem(f"POINT:SCALE is {lay.scale}, not a usable scale")
    rate = _first(lay.param("POINT", "RATE"), h_rate)
    lay.rate = float(rate)
    if (not np.isfinite(lay.rate) or lay.rate <= 0) and h_points:
        raise FormatProblem(f"frame rate is {lay.rate}, not a usable rate")
    data_start = int(_first(lay.param("POINT", "DATA_START"), h_data_start)) & 0xFFFF
    if data_start == 0:  # some writers leave the parameter unset; the header then rules
        data_start = h_data_start
    if data_start != h_data_start:
        raise FormatProblem(
            f"header says point data starts at block {h_data_start}, POINT:DATA_START says {data_start}"
        )
    if data_start <= pblock:
        raise FormatProblem(f"point data is said to start at block {data_start}, inside the parameter section")
    lay.data_offset = (data_start - 1) * 512
    lay.n_frames = _frame_count(lay, h_first, h_last, path) if (h_points or h_analog) else max(0, h_last - h_first + 1)
    span = trial_fields(lay)
    if span is not None and span[0] > U16_FULL:  # the header's 16-bit first frame cannot say
        lay.first_frame = span[0]
    needed = lay.data_offset + lay.n_frames * lay.frame_bytes
    if needed > size:
        _read_short(lay, size, needed)
    if h_points:
        labels = point_labels(lay)
        if len(labels) < h_points:
            raise FormatProblem(f"POINT:LABELS names {len(labels)} markers but the file has {h_points} points")
    if lay.n_frames and not (np.isfinite(lay.rate) and lay.rate > 0):
        raise FormatProblem(f"frame rate is {lay.rate:g}: a take needs a positive frame rate to be placed in time")
    _check_rotations(lay)
    return lay


BLOCK = 512  # C3D files are made of 512-byte blocks


def _read_short(lay: Layout, size: int, needed: int) -> None:
    """The file holds fewer frames than it states: read the complete ones, and say why.

    A real NDI Optotrak export states 1149 frames and holds exactly 29, ending on a frame that
    is no block boundary: its writer stopped early and left the count stale. A copy cut short
    (an interrupted transfer, a full disk) ends on a block boundary, or inside a frame; such a
    file is marked ``truncation``, and the loader refuses it unless the user accepts it."""
    stated = lay.n_frames
    held, rest = divmod(size - lay.data_offset, lay.frame_bytes) if lay.frame_bytes else (0, 1)
    if held <= 0:
        raise FormatProblem(
            f"file is truncated: it should hold {stated} frames ({needed} bytes) "
            f"but has {size} bytes, room for no complete frame"
        )
    lay.n_frames = int(held)
    if rest == 0 and size % BLOCK:
        lay.warnings.append(
            f"file states {stated} frames but its data holds exactly {held} complete frames; "
            f"reading {held}. If the file was copied or written incompletely, it is truncated."
        )
        return
    end = "ends on a block boundary" if rest == 0 else "ends inside a frame"
    lay.truncation = (
        f"file is truncated: it states {stated} frames ({needed} bytes) but has {size} bytes and {end}, "
        f"room for only {held} complete frames"
    )
    lay.warnings.append(
        f"file is truncated: it states {stated} frames but holds only {held} complete frames; "
        f"the {held} are read, the rest of the take is missing"
    )


ROTATION_WORDS = 17  # a 4x4 matrix and a reliability word per rotation sample


def _check_rotations(lay: Layout) -> None:
    """A ROTATION block (orientation data, e.g. Theia3D) must fit in the file like the points.

    mocapfill does not read rotations, but a file cut inside them is still a damaged file;
    without this check it would open as if nothing were missing.
    """
    group = lay.parameters.get("ROTATION")
    if not group or not lay.n_frames:
        return
    used, start, ratio = (_first(lay.param("ROTATION", k), 0) for k in ("USED", "DATA_START", "RATIO"))
    used, start, ratio = int(used or 0) & 0xFFFF, int(start or 0) & 0xFFFF, max(1, int(ratio or 1) & 0xFFFF)
    if not used:
        return
    if start < 2:
        raise FormatProblem(f"ROTATION:DATA_START is {start}, not a block of the file")
    needed = (start - 1) * 512 + lay.n_frames * ratio * used * ROTATION_WORDS * lay.word
    if needed > lay.file_size:
        raise FormatProblem(
            f"file is truncated: its rotation data needs {needed} bytes ({lay.n_frames} frames of {used} "
            f"rotations) but the file has {lay.file_size}"
        )


U16_FULL = 0xFFFF  # a 16-bit frame field at its ceiling says "this many or more"


def _frame_counts(lay: Layout, h_first: int, h_last: int) -> tuple[dict[str, int], dict[str, int]]:
    """Every frame count the file states: (exact counts, lower bounds from 16-bit fields at their ceiling).

    Past 65,535 frames the header and POINT:FRAMES cannot say (writers clamp them at 65,535 or
    let them wrap), so POINT:LONG_FRAMES and TRIAL:ACTUAL_START/END_FIELD (32-bit) decide.
    """
    exact: dict[str, int] = {}
    at_least: dict[str, int] = {}
    (at_least if h_last >= U16_FULL else exact)["the header"] = h_last - h_first + 1
    point = lay.parameters.get("POINT", {})
    if "FRAMES" in point and lay.n_points:
        fp = int(_first(point["FRAMES"].value, 0))
        if point["FRAMES"].type == 2:
            fp &= U16_FULL
            (at_least if fp == U16_FULL else exact)["POINT:FRAMES"] = fp
        else:
            exact["POINT:FRAMES"] = fp
    long = _first(lay.param("POINT", "LONG_FRAMES"))
    if long is not None and np.isfinite(float(long)) and float(long) > 0:
        exact["POINT:LONG_FRAMES"] = int(round(float(long)))
    span = trial_fields(lay)
    if span is not None:
        exact["TRIAL:ACTUAL_END_FIELD"] = span[1] - span[0] + 1
    return exact, at_least


def trial_fields(lay: Layout) -> tuple[int, int] | None:
    """TRIAL:ACTUAL_START_FIELD and ACTUAL_END_FIELD as 32-bit frame numbers (two 16-bit words, low first)."""
    end_field = lay.param("TRIAL", "ACTUAL_END_FIELD")
    start_field = lay.param("TRIAL", "ACTUAL_START_FIELD")
    if not all(isinstance(v, np.ndarray) and v.size >= 2 for v in (end_field, start_field)):
        return None
    assert isinstance(end_field, np.ndarray) and isinstance(start_field, np.ndarray)
    e = (int(end_field[0]) & U16_FULL) | ((int(end_field[1]) & U16_FULL) << 16)
    s = (int(start_field[0]) & U16_FULL) | ((int(start_field[1]) & U16_FULL) << 16)
    return s, e


def _data_frames(path: Path | None, lay: Layout, floor: int) -> int:
    """Complete frames the point block holds, less trailing zero padding past ``floor``.

    A writer pads the file to a 512-byte block with zero bytes; a real frame never is all
    zeros (a missing sample has a negative fourth word), so padding is not read as frames.
    """
    held = max(0, (lay.file_size - lay.data_offset) // max(lay.frame_bytes, 1))
    if path is None or held <= floor:
        return held
    check = min(held - floor, 512 // max(lay.frame_bytes, 1) + 1)
    with open(path, "rb") as f:
        f.seek(lay.data_offset + (held - check) * lay.frame_bytes)
        tail = np.frombuffer(f.read(check * lay.frame_bytes), dtype=np.uint8).reshape(check, lay.frame_bytes)
    zero = np.asarray(~tail.any(axis=1))
    trailing = int(np.argmin(zero[::-1])) if not zero.all() else check
    return held - trailing


def _frame_count(lay: Layout, h_first: int, h_last: int, path: Path | None = None) -> int:
    """Frames in the file, cross-checked against the file's size.

    When the stated counts disagree (some vendors leave a stale header), the one whose data
    ends exactly where the file ends wins; anything else is an error, not a guess. When only
    16-bit fields at their ceiling speak (ezc3d writes 65,535 for a longer take), every
    frame the data holds is read, with a warning.
    """
    exact, at_least = _frame_counts(lay, h_first, h_last)
    floor = max(at_least.values(), default=0)
    if not exact:
        if not at_least:
            raise FormatProblem("the file states no usable frame count")
        held = _data_frames(path, lay, floor)
        if held > floor:
            said = " and ".join(at_least)
            lay.warnings.append(
                f"{said} say{'s' if len(at_least) == 1 else ''} {floor} frames, the most a 16-bit count can hold, "
                f"and the file has no POINT:LONG_FRAMES or TRIAL:ACTUAL_END_FIELD; its data holds {held} complete "
                f"frames, so all {held} are read"
            )
            return held
        return floor
    avail = lay.file_size - lay.data_offset
    distinct = sorted(set(exact.values()))
    if any(n <= 0 for n in distinct):
        bad = next(k for k, v in exact.items() if v <= 0)
        raise FormatProblem(f"{bad} gives an empty or reversed frame range")
    if len(distinct) == 1:
        n = distinct[0]
    else:
        fits = [n for n in distinct if 0 <= avail - n * lay.frame_bytes < 512 + lay.frame_bytes]
        if len(fits) != 1:
            said = " but ".join(f"{k} says {v} frames" for k, v in exact.items())
            raise FormatProblem(said)
        n = fits[0]
        others = ", ".join(f"{k} says {v}" for k, v in exact.items())
        lay.warnings.append(f"frame counts disagree ({others}); using {n}, which matches the file's size")
    if n < floor:
        lay.warnings.append(f"{' and '.join(at_least)} say at least {floor} frames but {n} are stated; using {n}")
    return n


def point_labels(lay: Layout) -> list[str]:
    """POINT:LABELS, continued in LABELS2, LABELS3, ... for files with more than 255 points."""
    out: list[str] = []
    for key in ["LABELS"] + [f"LABELS{i}" for i in range(2, 100)]:
        v = lay.param("POINT", key)
        if v is None:
            break
        out.extend([v] if isinstance(v, str) else v)
    return out[: lay.n_points]


def read_points(path: Path, lay: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """positions (F, M, 3) float64 with NaN where missing, residuals (F, M), camera masks (F, M).

    A sample is missing when its fourth word is negative or all three coordinates are zero.
    """
    F, M = lay.n_frames, lay.n_points
    per_frame = 4 * M + lay.analog_per_frame
    count = F * per_frame
    with open(path, "rb") as f:
        f.seek(lay.data_offset)
        raw = np.fromfile(f, dtype=np.uint8, count=count * lay.word)
    if raw.size != count * lay.word:
        raise FormatProblem("file ended while reading the point data")
    if lay.is_float:
        vals = decode_float(raw, lay.processor).reshape(F, per_frame)[:, : 4 * M].reshape(F, M, 4)
        xyz = vals[..., :3].astype(np.float64)
        w = vals[..., 3]
        invalid = w < 0
        word = np.where(invalid, 0, np.nan_to_num(w, nan=0, posinf=0)).astype(np.int64)
    else:
        ints = raw.view(_int_dtype(lay.processor, "i2")).reshape(F, per_frame)[:, : 4 * M].reshape(F, M, 4)
        xyz = ints[..., :3].astype(np.float64) * lay.scale
        w = ints[..., 3].astype(np.int64)
        invalid = w < 0
        word = np.where(invalid, 0, w)
    # The fourth word as the C3D standard defines it: low byte the residual (in units of
    # |POINT:SCALE|), high byte the mask of cameras that saw the marker (bit 8 = camera 1).
    # ezc3d 1.7.2 reads the two bytes the other way round; the `c3d` package follows the standard.
    residual = (word & 0xFF).astype(np.float32) * np.float32(abs(lay.scale))
    cameras = ((word >> 8) & 0x7F).astype(np.uint8)
    zero = (xyz == 0).all(axis=2)
    missing = invalid | zero | ~np.isfinite(xyz).all(axis=2)
    residual[missing] = -1.0
    xyz[missing] = np.nan
    return xyz, residual, cameras


def sample_offsets(lay: Layout, frames: np.ndarray, marker: int) -> np.ndarray:
    """Byte offsets of the first coordinate of ``marker`` in each of ``frames``."""
    return lay.data_offset + np.asarray(frames, dtype=np.int64) * lay.frame_bytes + marker * 4 * lay.word


def encode_samples(lay: Layout, xyz: np.ndarray) -> np.ndarray:
    """(n, 3) filled positions as the file's (n, 4 * word) bytes: residual 0, no cameras."""
    xyz = np.asarray(xyz, dtype=np.float64)
    n = xyz.shape[0]
    if lay.is_float:
        vals = np.zeros((n, 4), dtype=np.float32)
        vals[:, :3] = xyz
        return np.frombuffer(encode_float(vals, lay.processor), dtype=np.uint8).reshape(n, 16)
    q = np.rint(xyz / lay.scale)
    if (np.abs(q) > 32767).any():
        raise FormatProblem("a filled position is outside the range this integer-format file can store")
    ints = np.zeros((n, 4), dtype=_int_dtype(lay.processor, "i2"))
    ints[:, :3] = q
    return ints.view(np.uint8).reshape(n, 8)
