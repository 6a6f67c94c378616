"""Best rigid transform (Kabsch, no reflection), batched over frames, optionally weighted.

One implementation for the rigid-body fill, the root frame of normalisation, and the
alignment of neighbour poses.
"""

from __future__ import annotations

import numpy as np

POLAR_MIN_BATCH = 400  # fewer fits than this: LAPACK's SVD is quicker than the iteration's overhead
POLAR_MIN_DET = 1e-6
POLAR_ITERATIONS = 30


def rigid_fit(ref: np.ndarray, obs: np.ndarray, weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rotations R (F, 3, 3) and translations t (F, 3) with obs[f] ~ R[f] @ ref[f] + t[f].

    ``ref`` is (c, 3), shared by all frames, or (F, c, 3); ``obs`` is (F, c, 3). With ``weight``
    (F, c), points of weight 0 are ignored and may be NaN.
    """
    obs = np.asarray(obs, dtype=float)
    ref = np.broadcast_to(np.asarray(ref, dtype=float), obs.shape)
    if weight is None:  # unit weights: the products with them are exact, so they are left out
        count = float(obs.shape[1]) if obs.shape[1] else 1e-12
        mu_o = obs.sum(axis=1) / count
        mu_r = ref.sum(axis=1) / count
        cr, co = ref - mu_r[:, None], obs - mu_o[:, None]
        h = np.einsum("fci,fcj->fij", cr, co)
    else:
        w = np.asarray(weight, dtype=float)
        keep = w[..., None] > 0
        obs, ref = np.where(keep, obs, 0.0), np.where(keep, ref, 0.0)
        w3 = w[..., None]
        wsum = np.maximum(w.sum(axis=1), 1e-12)[:, None]
        mu_o = (w3 * obs).sum(axis=1) / wsum
        mu_r = (w3 * ref).sum(axis=1) / wsum
        cr, co = ref - mu_r[:, None], obs - mu_o[:, None]
        h = np.einsum("fci,fcj->fij", w3 * cr, co)
    if weight is None and obs.shape[1] == 3 and len(h) >= POLAR_MIN_BATCH:
        # three points span only a plane, so h has rank 2 and no polar factor; the planes'
        # normals are what Kabsch maps onto each other, and added as one more point pair
        # they make h full rank without changing the best rotation
        nr = np.cross(cr[:, 1] - cr[:, 0], cr[:, 2] - cr[:, 0])
        no = np.cross(co[:, 1] - co[:, 0], co[:, 2] - co[:, 0])
        nr /= np.maximum(np.linalg.norm(nr, axis=1), 1e-300)[:, None]
        no /= np.maximum(np.linalg.norm(no, axis=1), 1e-300)[:, None]
        k = np.sqrt((h**2).sum(axis=(1, 2))) / 2
        h = h + k[:, None, None] * np.einsum("fi,fj->fij", nr, no)
    rot = _rotations(h)
    return rot, mu_o - np.einsum("fij,fj->fi", rot, mu_r)


def _svd_rotations(h: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(u @ vt))
    d[d == 0] = 1.0
    vt = vt.copy()
    vt[:, 2, :] *= d[:, None]
    return np.einsum("fji,fkj->fik", vt, u)


def _rotations(h: np.ndarray) -> np.ndarray:
    """The rotation R maximising trace(R H) for each 3 x 3 ``h``.

    Large batches (the rigid fill tries ~1,000 fits per gap) use the polar factor of ``h``
    by scaled Newton iteration, all elementwise: 4x faster than LAPACK's per-matrix SVD.
    Where ``h`` is a reflection or nearly singular the polar factor is not the answer, and
    those matrices (and any that do not converge) go to the SVD.
    """
    if len(h) < POLAR_MIN_BATCH:
        return _svd_rotations(h)
    size = np.sqrt((h**2).sum(axis=(1, 2)))
    x = h / np.where(size > 0, size, 1.0)[:, None, None]
    det = _cofactor_det(x)[1]
    good = det > POLAR_MIN_DET  # unit-norm h: a well-conditioned proper rotation has det ~ 0.19
    # the nine entries as contiguous arrays: the iteration is elementwise, and strided 3 x 3
    # views cost a quarter more; every sum is written out in numpy's own order (below), so the
    # result is the same to the bit as the iteration on (n, 3, 3) arrays
    xg = [np.ascontiguousarray(e) for e in x[good].reshape(-1, 9).T]
    converged = np.zeros(len(xg[0]), dtype=bool)
    for _ in range(POLAR_ITERATIONS):
        cof, d = _cofactor_det_entries(xg)
        inv_t = [c / d for c in cof]
        g = np.sqrt(np.sqrt(_sum_squares_9(inv_t) / _sum_squares_9(xg)))
        new = [0.5 * (g * e + i / g) for e, i in zip(xg, inv_t)]
        change = np.abs(new[0] - xg[0])
        for n_e, x_e in zip(new[1:], xg[1:]):
            np.maximum(change, np.abs(n_e - x_e), out=change)
        converged = change < 1e-13
        xg = new
        if converged.all():
            break
    rot = np.empty_like(h)
    rot[good] = np.transpose(np.stack(xg, axis=1).reshape(-1, 3, 3), (0, 2, 1))
    redo = ~good
    redo[np.flatnonzero(good)[~converged]] = True
    if redo.any():
        rot[redo] = _svd_rotations(h[redo])
    return rot


def _sum_squares_9(e: list[np.ndarray]) -> np.ndarray:
    """``(x**2).sum(axis=(1, 2))`` of 3 x 3s given as their nine entries, in numpy's pairwise
    order for nine contiguous values (eight partial sums, paired, then the ninth)."""
    p = [v * v for v in e]
    return ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7])) + p[8]


def _cofactor_det_entries(e: list[np.ndarray]) -> tuple[list[np.ndarray], np.ndarray]:
    """``_cofactor_det`` on the nine entries (row-major) of many 3 x 3s."""
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = e
    cof = [
        b1 * c2 - b2 * c1,
        b2 * c0 - b0 * c2,
        b0 * c1 - b1 * c0,
        c1 * a2 - c2 * a1,
        c2 * a0 - c0 * a2,
        c0 * a1 - c1 * a0,
        a1 * b2 - a2 * b1,
        a2 * b0 - a0 * b2,
        a0 * b1 - a1 * b0,
    ]
    return cof, a0 * cof[0] + a1 * cof[1] + a2 * cof[2]


def _cofactor_det(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cofactor matrices (inverse transposed times determinant) and determinants of 3 x 3s."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = (x[:, i].T for i in range(3))
    cof = np.empty_like(x)
    cof[:, 0, 0], cof[:, 0, 1], cof[:, 0, 2] = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    cof[:, 1, 0], cof[:, 1, 1], cof[:, 1, 2] = c1 * a2 - c2 * a1, c2 * a0 - c0 * a2, c0 * a1 - c1 * a0
    cof[:, 2, 0], cof[:, 2, 1], cof[:, 2, 2] = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return cof, a0 * cof[:, 0, 0] + a1 * cof[:, 0, 1] + a2 * cof[:, 0, 2]
