"""Gaps that vanish together, and where to hide their pattern in visible data to test fills.

A body part that vanishes for two seconds is many gaps (one per marker) that belong
together: ``auto`` chooses one method for them, the review shows them, fills them, accepts
and rejects them as one. Chains of gaps that merely touch (scattered occlusions) stay apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.gaps import Gap

MIN_TEST_FRAMES = 6
TEST_ROUNDS = ((-1, False), (1, False), (-1, True), (1, True))  # (side, further out)


@dataclass
class Group:
    gaps: list[Gap]
    start: int
    stop: int

    @property
    def span(self) -> int:
        return self.stop - self.start


def group_gaps(gaps: list[Gap]) -> list[Group]:
    """Gaps that vanish together: linked when their overlap covers at least half of each.

    Chains of gaps that merely touch (scattered occlusions on many markers) stay apart, so each
    short occlusion is tested and chosen on its own instead of the whole take getting one method;
    so does a short flicker inside a marker's long absence (a marker missing for most of the
    take would otherwise pull every gap it overlaps into one group).
    """
    order = sorted(range(len(gaps)), key=lambda i: (gaps[i].start, gaps[i].stop))
    parent = list(range(len(gaps)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    active: list[int] = []
    for i in order:
        g = gaps[i]
        active = [j for j in active if gaps[j].stop > g.start]
        for j in active:
            h = gaps[j]
            overlap = min(g.stop, h.stop) - max(g.start, h.start)
            if overlap >= 0.5 * max(g.frames, h.frames):
                parent[root(i)] = root(j)
        active.append(i)
    members: dict[int, list[Gap]] = {}
    for i in order:
        members.setdefault(root(i), []).append(gaps[i])
    groups = [Group(m, min(g.start for g in m), max(g.stop for g in m)) for m in members.values()]
    return sorted(groups, key=lambda gr: (gr.start, gr.stop))


def _test_gaps(group: Group, shift: int, length: int) -> list[Gap]:
    """The group's pattern moved by ``shift`` frames, cut to its first ``length`` frames."""
    end = group.start + length
    out = []
    for g in group.gaps:
        a, b = g.start, min(g.stop, end)
        if a < b:
            out.append(Gap(g.marker, a + shift, b + shift))
    return out


def _fits(tests: list[Gap], visible: np.ndarray, used: np.ndarray) -> bool:
    n_frames = visible.shape[0]
    for t in tests:
        if t.start < 1 or t.stop > n_frames - 1:  # keep a visible border on both sides
            return False
        rows = slice(t.start - 1, t.stop + 1)
        if not visible[rows, t.marker].all() or used[rows, t.marker].any():
            return False
    return True


def place_tests(groups: list[Group], visible: np.ndarray, side: int, far: bool = False) -> dict[int, list[Gap]]:
    """For each group, hidden test gaps near it on ``side`` (-1 before, +1 after); ``far`` looks
    one step further out. Test gaps of different groups never share a marker's samples."""
    used = np.zeros(visible.shape, dtype=bool)
    placed: dict[int, list[Gap]] = {}
    for i, gr in enumerate(groups):
        length = gr.span
        while length >= MIN_TEST_FRAMES or length == gr.span:
            margins = (length // 2 + 5, length + 10, 2 * length + 20, 4 * length + 40)
            for margin in margins[2:] if far else margins[:3]:
                shift = side * (margin + (length if side < 0 else gr.span))
                tests = _test_gaps(gr, shift, length)
                if tests and _fits(tests, visible, used):
                    placed[i] = tests
                    for t in tests:
                        used[t.start - 1 : t.stop + 1, t.marker] = True
                    break
            if i in placed or length <= MIN_TEST_FRAMES:
                break
            length //= 2
    return placed
