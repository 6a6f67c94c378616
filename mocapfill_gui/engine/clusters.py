"""Which markers move rigidly together: the root cluster a pose is normalised on.

Shared by the prior fill (its root frame) and by unit guessing (a pelvis has a known size);
a known pelvis set wins, else the most rigid cluster is grown greedily.
"""

from __future__ import annotations

import numpy as np

CMU_PELVIS = ("LFWT", "RFWT", "LBWT", "RBWT")
PREFERRED_CLUSTERS = (CMU_PELVIS, ("LASI", "RASI", "LPSI", "RPSI"), ("LASI", "RASI", "SACR"))


class RootError(ValueError):
    """No usable root cluster; the message says why."""


def _pairwise_distance_spread(positions: np.ndarray, idx: list[int]) -> np.ndarray:
    """Relative std of the distance between each pair of ``idx`` markers over time.

    The distances of one marker to all later ones are made in one array operation (a pair at a
    time cost 0.2 s per call on a 50-marker take, and O(markers^2) Python steps on wide ones);
    each pair's mean and std are then reduced along its own contiguous row (all rows at once
    where none has a gap), which numpy sums exactly as it summed the pair alone: the figures
    are the same to the last bit (tests/test_engine_speed_same.py)."""
    n = len(idx)
    spread = np.full((n, n), np.inf)
    frames = positions.shape[0]
    for a in range(n - 1):
        diff = positions[:, idx[a + 1 :]] - positions[:, idx[a]][:, None]
        rows = np.ascontiguousarray(np.sqrt(np.add.reduce(diff * diff, axis=2)).T)  # (later markers, frames)
        ok = np.isfinite(rows)
        full = ok.all(axis=1)
        if frames >= 10 and full.any():  # rows without a gap: their statistics in one reduction each
            sel = np.flatnonzero(full)
            mean = rows[sel].mean(axis=1)
            std = rows[sel].std(axis=1)
            good = mean > 0
            b = a + 1 + sel[good]
            spread[a, b] = spread[b, a] = std[good] / mean[good]
        for j in np.flatnonzero(~full):
            d = rows[j][ok[j]]
            if d.size >= 10:
                mean = d.mean()
                if mean > 0:
                    b = a + 1 + j
                    spread[a, b] = spread[b, a] = d.std() / mean + 1e-3 * (d.size < frames / 2)
    return spread


def find_root_cluster(positions: np.ndarray, labels: list[str], size: int = 4) -> tuple[str, ...]:
    """Labels of the root cluster: a known pelvis set if present, else the most rigid one.

    The fallback grows a cluster greedily from the most rigid pair, adding the marker whose
    distances to the cluster vary least, so it costs O(markers^2) rather than a search over
    every subset.
    """
    present = {lab for i, lab in enumerate(labels) if np.isfinite(positions[:, i]).all(axis=1).mean() > 0.2}
    for cluster in PREFERRED_CLUSTERS:
        if all(c in present for c in cluster):
            return cluster
    idx = [i for i, lab in enumerate(labels) if lab in present and not lab.startswith("*")]
    if len(idx) < 3:
        raise RootError("fewer than three markers are visible often enough to define a root")
    spread = _pairwise_distance_spread(positions, idx)
    a, b = np.unravel_index(np.argmin(spread), spread.shape)
    chosen = [int(a), int(b)]
    while len(chosen) < min(size, len(idx)):
        rest = [j for j in range(len(idx)) if j not in chosen]
        cost = [spread[j, chosen].max() for j in rest]
        best = rest[int(np.argmin(cost))]
        if not np.isfinite(spread[best, chosen].max()):
            break
        chosen.append(best)
    if len(chosen) < 3:
        raise RootError("no three markers keep constant distances; cannot define a root")
    return tuple(labels[idx[j]] for j in sorted(chosen))
