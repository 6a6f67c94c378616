"""Which markers to join with sticks in the 3-D view.

For the CMU 41-marker set the sticks follow the body; for any other marker set, markers that
keep a constant distance to each other (same rigid segment) are joined to their nearest such
partners, which gives a readable figure without knowing the set.
"""

from __future__ import annotations

import numpy as np

_SIDE = [
    ("SHO", "UPA"),
    ("UPA", "ELB"),
    ("ELB", "FRM"),
    ("FRM", "WRA"),
    ("FRM", "WRB"),
    ("WRA", "WRB"),
    ("WRA", "FIN"),
    ("WRB", "FIN"),
    ("SHO", "CLAV"),
    ("SHO", "C7"),
    ("FHD", "BHD"),
    ("BHD", "C7"),
    ("FWT", "BWT"),
    ("FWT", "THI"),
    ("THI", "KNE"),
    ("KNE", "SHN"),
    ("SHN", "ANK"),
    ("ANK", "HEE"),
    ("HEE", "TOE"),
    ("ANK", "MT5"),
    ("MT5", "TOE"),
    ("HEE", "MT5"),
    ("FWT", "STRN"),
    ("BWT", "T10"),
]
_MIDDLE = ["CLAV", "C7", "STRN", "T10"]


def _side(name: str, s: str) -> str:
    return name if name in _MIDDLE else s + name


CMU_STICKS: list[tuple[str, str]] = [(_side(a, s), _side(b, s)) for s in "LR" for a, b in _SIDE] + [
    ("LFHD", "RFHD"),
    ("LBHD", "RBHD"),
    ("LFWT", "RFWT"),
    ("LBWT", "RBWT"),
    ("C7", "T10"),
    ("CLAV", "STRN"),
    ("T10", "RBAC"),
    ("C7", "RBAC"),
]
CMU_MARKERS = sorted({m for pair in CMU_STICKS for m in pair})


def cmu_sticks(labels: list[str]) -> list[tuple[int, int]]:
    idx = {lab: i for i, lab in enumerate(labels)}
    return [(idx[a], idx[b]) for a, b in CMU_STICKS if a in idx and b in idx]


def rigid_sticks(
    positions: np.ndarray, max_frames: int = 200, tolerance: float = 0.03, per_marker: int = 2
) -> list[tuple[int, int]]:
    """Pairs whose distance varies by less than ``tolerance`` of its mean, nearest first."""
    F, M, _ = positions.shape
    if F == 0 or M < 2:
        return []
    rows = positions[np.linspace(0, F - 1, min(F, max_frames)).astype(int)]
    d = np.linalg.norm(rows[:, :, None, :] - rows[:, None, :, :], axis=-1)  # (f, M, M)
    count = np.isfinite(d).sum(axis=0)
    mean, spread = _nanmean(d), _nanstd(d)
    ok = (count >= max(5, rows.shape[0] // 4)) & (spread < tolerance * np.maximum(mean, 1e-9))
    np.fill_diagonal(ok, False)
    pairs: set[tuple[int, int]] = set()
    for i in range(M):
        cand = np.flatnonzero(ok[i])
        for j in cand[np.argsort(mean[i, cand])][:per_marker]:
            pairs.add((min(i, int(j)), max(i, int(j))))
    return sorted(pairs)


def _nanmean(d: np.ndarray) -> np.ndarray:
    n = np.isfinite(d).sum(axis=0)
    s = np.where(np.isfinite(d), d, 0).sum(axis=0)
    return np.where(n > 0, s / np.maximum(n, 1), np.inf)


def _nanstd(d: np.ndarray) -> np.ndarray:
    m = _nanmean(d)
    n = np.isfinite(d).sum(axis=0)
    dev = np.where(np.isfinite(d), (d - m[None]) ** 2, 0).sum(axis=0)
    return np.where(n > 1, np.sqrt(dev / np.maximum(n - 1, 1)), np.inf)


def sticks_for(labels: list[str], positions: np.ndarray) -> list[tuple[int, int]]:
    """The CMU figure when most of its markers are present, else constant-distance pairs."""
    present = set(labels) & set(CMU_MARKERS)
    if len(present) >= 0.75 * len(CMU_MARKERS):
        return cmu_sticks(labels)
    return rigid_sticks(positions)


def sticks_by_subject(canonical: list[str], subjects: list[str], positions: np.ndarray) -> list[tuple[int, int]]:
    """Sticks of each actor on their own markers, never from one actor to another."""
    names = list(dict.fromkeys(subjects))
    if len(names) <= 1:
        return sticks_for(canonical, positions)
    out: list[tuple[int, int]] = []
    for s in names:
        cols = [i for i, x in enumerate(subjects) if x == s]
        local = sticks_for([canonical[i] for i in cols], positions[:, cols])
        out.extend((cols[a], cols[b]) for a, b in local)
    return out


# -- bone lengths: a fill that stretches or shrinks a segment ------------------------------------
BONE_SAMPLE_FRAMES = 4000  # frames the median length is taken over (spread through the take)


def stick_lengths(positions: np.ndarray, sticks: np.ndarray) -> np.ndarray:
    """Length of every stick in every frame: (..., n_sticks), NaN where an end is missing."""
    sticks = np.asarray(sticks, dtype=np.int64).reshape(-1, 2)
    a, b = positions[..., sticks[:, 0], :], positions[..., sticks[:, 1], :]
    return np.linalg.norm(a - b, axis=-1)


def median_lengths(positions: np.ndarray, sticks: np.ndarray) -> np.ndarray:
    """Each stick's median length over the frames where both its ends were seen (NaN: never).

    ``positions`` are the take's own samples (gaps NaN, no fills), so the median is what the
    segment measures in the recording, the yardstick a fill is held to."""
    sticks = np.asarray(sticks, dtype=np.int64).reshape(-1, 2)
    if positions.shape[0] == 0 or len(sticks) == 0:
        return np.full(len(sticks), np.nan)
    rows = np.unique(np.linspace(0, positions.shape[0] - 1, min(positions.shape[0], BONE_SAMPLE_FRAMES)).astype(int))
    lengths = stick_lengths(positions[rows], sticks)
    out = np.full(len(sticks), np.nan)
    seen = np.isfinite(lengths).any(axis=0)
    if seen.any():
        out[seen] = np.nanmedian(lengths[:, seen], axis=0)
    return out


def length_deviation(positions: np.ndarray, sticks: np.ndarray, medians: np.ndarray) -> np.ndarray:
    """|length / median - 1| of every stick (..., n_sticks); NaN where it cannot be said."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(stick_lengths(positions, sticks) / np.where(medians > 0, medians, np.nan) - 1.0)
