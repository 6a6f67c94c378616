"""Gap report: exactly the gaps cut into a complete take, and the CLI tables built on it."""

from __future__ import annotations

import numpy as np

from helpers import write_with_gaps
from mocapfill_gui.core.gaps import Gap, find_gaps, runs, segments
from mocapfill_gui.core.take import load_take


def test_runs():
    assert runs(np.array([0, 1, 1, 0, 1], bool)) == [(1, 3), (4, 5)]
    assert runs(np.array([], bool)) == []
    assert runs(np.ones(3, bool)) == [(0, 3)]


def test_cut_gaps_are_reported_exactly(shared_take, tmp_path):
    take = shared_take("85_02.c3d")
    assert find_gaps(take.positions).gaps == []  # a complete take
    lw, rk, head = take.canonical.index("LWRA"), take.canonical.index("RKNE"), take.canonical.index("LFHD")
    cuts = [(lw, 0, 30), (lw, 100, 220), (rk, 150, 151), (head, 700, 810), (rk, 400, 640)]
    gapped = load_take(write_with_gaps(take, cuts, tmp_path / "cut.c3d"))
    report = find_gaps(gapped.positions)
    assert report.gaps == sorted(Gap(m, a, b) for m, a, b in cuts)
    assert report.fully_missing == []
    assert report.longest == Gap(rk, 400, 640)
    n_missing = sum(b - a for _, a, b in cuts)
    assert report.missing_fraction == n_missing / (take.n_frames * take.n_markers)
    # frames grouped by their set of missing markers
    seg = {(s.start, s.stop): s.missing for s in report.segments}
    assert seg[(100, 150)] == (lw,)
    assert seg[(150, 151)] == tuple(sorted((lw, rk)))
    assert seg[(151, 220)] == (lw,)
    assert sum(s.stop - s.start for s in report.segments) == 30 + 120 + 110 + 240


def test_fully_missing_marker_is_not_a_gap(shared_take):
    take = shared_take("01_01.c3d")
    pos = take.positions.copy()
    pos[:, 5] = np.nan
    report = find_gaps(pos)
    assert 5 in report.fully_missing and all(g.marker != 5 for g in report.gaps)


def test_segments_ignore_excluded_markers():
    miss = np.zeros((6, 3), bool)
    miss[:, 2] = True
    miss[2:4, 0] = True
    assert segments(miss, exclude=[2]) == [type(segments(miss)[0])(2, 4, (0,))]
