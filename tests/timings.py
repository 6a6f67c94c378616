"""Speed numbers measured by the tests, kept for ``benchmarks/interactive.py`` to print.

Tests never assert wall-clock limits (a busy CI machine would fail them); they record what
they measured here, and the benchmark, run on a quiet machine, compares it with the targets.
"""

from __future__ import annotations

import json

from conftest import ARTIFACTS

FOLDER = ARTIFACTS / "timings"


def record(name: str, **numbers: float | int | str) -> None:
    FOLDER.mkdir(parents=True, exist_ok=True)
    (FOLDER / f"{name}.json").write_text(json.dumps(numbers, indent=1))
    print(f"{name}: {numbers}")
