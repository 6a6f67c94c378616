"""Hand-crafted hostile files from the fault campaign: each is a clear error or a bounded load,
in the CLI and through the guarded loader, never a traceback or gigabytes in the parent."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from c3d_craft import craft, floats, ints, param
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import load_take

CLI = [sys.executable, "-m", "mocapfill_gui.cli.main"]


def test_a_zero_frame_rate_without_points_is_a_clear_error(tmp_path):
    p = craft(tmp_path / "zero_rate.c3d", {"ANALOG": {"USED": ints(0)}}, frames=(1, 50), rate=0.0)
    with pytest.raises(TakeError, match="frame rate is 0"):
        load_take(p)
    r = subprocess.run([*CLI, "gaps", str(p)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "frame rate is 0" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_text_parameter_claiming_millions_of_empty_strings_costs_nothing(tmp_path):
    """dims (0, 255, 255, 255, 10): no bytes of text, 166 million strings if taken literally."""
    p = craft(
        tmp_path / "huge_text.c3d",
        {"POINT": {"USED": ints(0), "RATE": floats(100.0)}, "X": {"LABELS": param(-1, (0, 255, 255, 255, 10), b"")}},
        data=b"\x00" * 540_000,
    )
    # the process's own peak (VmHWM): ru_maxrss would also count the pages of the big test
    # process it was started from, which Linux carries over to a child across exec
    code = (
        "import re, resource, sys; from pathlib import Path; from mocapfill_gui.core.take import load_take; "
        f"t = load_take({str(p)!r}); "
        "status = Path('/proc/self/status'); "
        "hwm = re.search(r'VmHWM:\\s+(\\d+)', status.read_text()) if status.exists() else None; "
        "peak = int(hwm.group(1)) if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss; "
        "print(len(t.layout.parameters['X']['LABELS'].value), peak)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    strings, peak_kb = (int(v) for v in r.stdout.split())
    assert strings == 0 and peak_kb < 400_000  # the parent stays small (it was 2.6 GB)


def test_a_rotation_only_file_cut_anywhere_in_its_data_is_truncated(vendor_path, tmp_path):
    src = vendor_path("C3DRotationExample.c3d")
    data = src.read_bytes()
    whole = load_take(src)
    assert whole.n_markers == 0
    needed = 2560 + 340 * 21 * 17 * 4  # the rotation block's real end; the rest is padding to 512 bytes
    cuts = [int(f * len(data)) for f in (0.3, 0.5, 0.7, 0.9, 0.99)] + [needed - 1]
    for i, n in enumerate(cuts):
        cut = Path(tmp_path / f"cut{i}.c3d")
        cut.write_bytes(data[:n])
        with pytest.raises(TakeError, match="truncated"):
            load_take(cut)
    padded = Path(tmp_path / "padding_cut.c3d")
    padded.write_bytes(data[:needed])  # only the padding is gone: every sample is there
    assert load_take(padded).n_frames == whole.n_frames
