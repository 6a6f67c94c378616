"""Speed numbers measured by the tests, kept for ``benchmarks/interactive.py`` to print.

Tests never assert wall-clock limits (a busy CI machine would fail them); they record what
they measured here, and the benchmark, run on a quiet machine, compares it with the targets.
"""

from __future__ import annotations

import json
import os

from conftest import ARTIFACTS

FOLDER = ARTIFACTS / "timings"


def record(name: str, **numbers: float | int | str) -> None:
    """Replaces ``<name>.json`` in one step, so the benchmark (or a test in another pytest-xdist
    worker) never reads half a file."""
    FOLDER.mkdir(parents=True, exist_ok=True)
    tmp = FOLDER / f".{name}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(numbers, indent=1))
    os.replace(tmp, FOLDER / f"{name}.json")
    print(f"{name}: {numbers}")
