"""Which markers move rigidly together: the root cluster a pose is normalised on.

Shared by the prior fill (its root frame) and by unit guessing (a pelvis has a known size);
a known pelvis set wins, else the most rigid cluster is grown greedily.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

CMU_PELVIS = ("LFWT", "RFWT", "LBWT", "RBWT")
PREFERRED_CLUSTERS = (CMU_PELVIS, ("LASI", "RASI", "LPSI", "RPSI"), ("LASI", "RASI", "SACR"))


class RootError(ValueError):
    """No usable root cluster; the message says why."""


def _pairwise_distance_spread(positions: np.ndarray, idx: list[int]) -> np.ndarray:
    """Relative std of the distance between each pair of ``idx`` markers over time."""
    n = len(idx)
    spread = np.full((n, n), np.inf)
    for a, b in combinations(range(n), 2):
        d = np.linalg.norm(positions[:, idx[a]] - positions[:, idx[b]], axis=1)
        d = d[np.isfinite(d)]
        if d.size >= 10 and d.mean() > 0:
            spread[a, b] = spread[b, a] = d.std() / d.mean() + 1e-3 * (d.size < positions.shape[0] / 2)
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
