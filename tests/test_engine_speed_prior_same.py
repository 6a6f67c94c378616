"""Speed-ups of the prior's compute paths (issue 8, after issue 9's skeleton term) checked against
the reference code they replace, kept here: on real takes, to the bit where the arithmetic is the
same, to ~1e-9 mm where a different (banded) solver does the same sums in another order."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.prior import distances


def learn_ref(local, cols, partners=distances.PARTNERS):
    """distances.learn as issue 9 wrote it: one nanpercentile per column."""
    n = len(local)
    if n == 0 or not cols:
        return distances.DistanceModel({})
    frames = local[np.unique(np.linspace(0, n - 1, min(n, distances.SAMPLE_FRAMES)).astype(int))]
    out = {}
    for c in cols:
        d = np.linalg.norm(frames - frames[:, c : c + 1], axis=2)
        seen = np.isfinite(d)
        count = seen.sum(axis=0)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lo, mid, hi = np.nanpercentile(d, [16, 50, 84], axis=0)
        sd = np.maximum(0.5 * (hi - lo), distances.MIN_SD_MM)
        ok = (
            (count >= distances.MIN_COMMON_FRAMES)
            & np.isfinite(mid)
            & (mid > 0)
            & (sd <= distances.MAX_RELATIVE_SD * mid)
        )
        ok[c] = False
        cand = np.flatnonzero(ok)
        best = cand[np.argsort(sd[cand], kind="stable")][:partners]
        out[c] = [(int(j), float(mid[j]), float(sd[j])) for j in best]
    return distances.DistanceModel(out)


def test_nan_percentiles_equal_numpy():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 20, 2000):
        d = rng.normal(size=(5, 9, n)) * 100
        d[rng.random(d.shape) < rng.choice([0.0, 0.3, 0.9])] = np.nan
        d[0, 0] = np.nan  # a slice with no finite value
        count = np.isfinite(d).sum(axis=-1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            want = np.nanpercentile(d, [16, 50, 84], axis=-1)
        got = distances._nan_percentiles(d, count)
        assert np.array_equal(got, want, equal_nan=True)


@pytest.mark.parametrize("name, block", [("01_01.c3d", None), ("HDM_mm_01-02_03_120.c3d", None), ("01_01.c3d", 1)])
def test_partners_learned_at_once_equal_one_column_at_a_time(take_path, monkeypatch, name, block):
    pos = load_take(take_path(name)).positions.astype(float)
    pos[300:500, 3:9] = np.nan  # a hidden body part, as a prior run sees the take
    cols = list(range(pos.shape[1]))
    if block is not None:
        monkeypatch.setattr(distances, "LEARN_BLOCK_BYTES", block)
    assert distances.learn(pos, cols).partners == learn_ref(pos, cols).partners
    assert distances.learn(pos, cols[5:9]).partners == learn_ref(pos, cols[5:9]).partners
