"""The error ranges on cases a new user tries: what the range says beside the true RMS error.

A take of two actors (tests/helpers.compose_two_actors: 01_01 as Ben, HDM_mm as Anna, 1200
frames) with a prior of the takes of an actor in neither (85_02, 85_12), so every fill is of
actors the prior never saw; the shipped calibration table states the ranges. Cases: Ben's LWRA
cut 1 s (auto), Ben's both arms cut 2 s (prior, k 32), Anna's both arms cut 2 s (prior, k 32).
Printed per case: the group's range and true error, then each marker's; and which groups
"Accept all better than 30 mm" takes whole (a group by its range as one unit).

    python benchmarks/range_examples.py
"""

from __future__ import annotations

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from helpers import compose_two_actors  # noqa: E402
from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill  # noqa: E402
from mocapfill_gui.engine.dispatch import fill_gaps  # noqa: E402
from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_at, labelled_only  # noqa: E402
from mocapfill_gui.engine.ranges.collect import true_error  # noqa: E402

TAKES = REPO.parent / "shared" / "data" / "takes"
PRIOR = [str(TAKES / "85_02.c3d"), str(TAKES / "85_12.c3d")]
LIMIT_MM = 30.0


def _case(ctx: FillContext, truth: np.ndarray, name: str, markers: list[str], start: int, seconds: float, opts):
    cut = cut_at(ctx, [list(ctx.names).index(m) for m in markers], start, start + int(seconds * ctx.rate))
    fills = [o for o in fill_gaps(cut.ctx, cut.gaps, opts) if isinstance(o, GapFill)]
    print(f"\n{name}: {len(fills)} of {len(cut.gaps)} filled with {opts.method}")
    print("| row | centre | 80 % range | true RMS | inside |")
    print("|---|---|---|---|---|")
    rows = []
    if fills and fills[0].error_range is not None and fills[0].error_range.group is not None:
        g = fills[0].error_range.group
        frames = [o.gap.frames for o in fills]
        t = float(np.sqrt(sum(true_error(o, truth) ** 2 * n for o, n in zip(fills, frames)) / sum(frames)))
        rows.append((f"group of {len(fills)}", g, t))
    for o in fills:
        if o.error_range is not None:
            rows.append((ctx.name_of(o.gap.marker), o.error_range.marker, true_error(o, truth)))
    for label, r, t in rows:
        inside = "yes" if r.low <= t <= r.high else ("below" if t < r.low else "above")
        print(f"| {label} | {r.centre:.1f} | {r.low:.1f}-{r.high:.1f} | {t:.1f} | {inside} |")
    unit = rows[0][1] if rows else None
    if unit is not None:
        verdict = "takes it whole" if unit.high < LIMIT_MM else "leaves it whole"
        print(f"Accept all better than {LIMIT_MM:g} mm {verdict} (upper end {unit.high:.1f} mm)")
    return rows


def main() -> int:
    a, b = load_take(TAKES / "01_01.c3d"), load_take(TAKES / "HDM_mm_01-02_03_120.c3d")
    with tempfile.TemporaryDirectory() as tmp:
        path, _hidden, truth = compose_two_actors(a, b, Path(tmp) / "ben_and_anna.c3d")
        ctx = labelled_only(FillContext.from_take(load_take(path)))
    # the composed take hides both arms where the hands meet: put the truth back, then cut our own
    ctx = replace(ctx, positions=truth.copy())
    arms = BODY_PARTS["both arms"]
    inside, n = 0, 0
    for name, markers, start, seconds, opts in (
        ("Ben LWRA 1 s", ["Ben:LWRA"], 300, 1.0, FillOptions(method="auto", prior=PRIOR)),
        ("Ben both arms 2 s", [f"Ben:{m}" for m in arms], 700, 2.0, FillOptions(method="prior", prior=PRIOR, k=32)),
        ("Anna both arms 2 s", [f"Anna:{m}" for m in arms], 700, 2.0, FillOptions(method="prior", prior=PRIOR, k=32)),
    ):
        rows = _case(ctx, truth, name, markers, start, seconds, opts)
        inside += sum(r.low <= t <= r.high for _, r, t in rows)
        n += len(rows)
    print(f"\n{inside} of {n} rows' true errors inside their 80 % range")
    return 0


if __name__ == "__main__":
    sys.exit(main())
