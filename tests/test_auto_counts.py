"""Auto never fills fewer gaps than a method alone, and never leaves one without every reason.

Over every take in ../shared/data, as it is and made hard (``tests/auto_counts.py``): where no
method fills a whole group of gaps that vanish together, auto decides per member, so each gap
some method filled is filled by auto too, and a gap it leaves names every method's reason.
"""

from __future__ import annotations

import pytest
from auto_counts import DATA, SINGLE, cases, count

from mocapfill_gui.engine.api import Unfillable
from mocapfill_gui.engine.auto.members import NOT_RUN

CASES = cases() if DATA.is_dir() else []


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_auto_fills_every_gap_a_method_alone_fills(case):
    row = count(case)
    if row is None:
        pytest.skip(f"{case.file.name} has no room for this case (too few markers or frames)")
    best = row.single[row.best]
    print(f"{row.case}: {row.n_gaps} gaps; best alone {row.best} {best.gaps} ({best.samples} samples), "
          f"auto {row.auto.gaps} ({row.auto.samples})")  # fmt: skip
    assert row.auto.gaps >= best.gaps
    for m, got in row.single.items():
        assert got.filled <= row.auto.filled, f"{m} filled gaps auto left: {sorted(got.filled - row.auto.filled)[:3]}"
    for o in row.auto_outcomes:
        if isinstance(o, Unfillable):
            assert o.reason and "()" not in o.reason
            assert NOT_RUN not in o.reason  # every method ran on every gap: such words are stale
            named = [m for m in SINGLE if f"{m}: " in o.reason]
            # a refusal made before any method ran (a marker seen too rarely) names no method
            assert named == list(SINGLE) or "no method could fill" not in o.reason, o.reason
