"""Best rigid transform (Kabsch, no reflection), batched over frames, optionally weighted.

One implementation for the rigid-body fill, the root frame of normalisation, and the
alignment of neighbour poses.
"""

from __future__ import annotations

import numpy as np


def rigid_fit(ref: np.ndarray, obs: np.ndarray, weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rotations R (F, 3, 3) and translations t (F, 3) with obs[f] ~ R[f] @ ref[f] + t[f].

    ``ref`` is (c, 3), shared by all frames, or (F, c, 3); ``obs`` is (F, c, 3). With ``weight``
    (F, c), points of weight 0 are ignored and may be NaN.
    """
    obs = np.asarray(obs, dtype=float)
    ref = np.broadcast_to(np.asarray(ref, dtype=float), obs.shape)
    if weight is None:
        w = np.ones(obs.shape[:2])
    else:
        w = np.asarray(weight, dtype=float)
        keep = w[..., None] > 0
        obs, ref = np.where(keep, obs, 0.0), np.where(keep, ref, 0.0)
    w3 = w[..., None]
    wsum = np.maximum(w.sum(axis=1), 1e-12)[:, None]
    mu_o = (w3 * obs).sum(axis=1) / wsum
    mu_r = (w3 * ref).sum(axis=1) / wsum
    h = np.einsum("fci,fcj->fij", w3 * (ref - mu_r[:, None]), obs - mu_o[:, None])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(u @ vt))
    d[d == 0] = 1.0
    vt = vt.copy()
    vt[:, 2, :] *= d[:, None]
    rot = np.einsum("fji,fkj->fik", vt, u)
    return rot, mu_o - np.einsum("fij,fj->fi", rot, mu_r)
