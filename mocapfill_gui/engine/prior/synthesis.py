"""Exact minimiser of E_pose + E_motion + E_smooth for one marker's missing run.

With the neighbour targets fixed every term is quadratic in the unknown positions, and each
coordinate of each marker decouples (we work in root-local coordinates), so one sparse
banded least-squares system per run, with three right-hand sides, gives the exact optimum.
The known samples on either side enter as fixed values of the same difference operators,
so the fill joins the real data without a jump in position or velocity.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

BORDER = 2  # fixed samples used on each side (enough for second differences)


def _difference_rows(n_ext: int, order: int) -> sp.csr_matrix:
    if order == 1:
        return sp.diags([-np.ones(n_ext - 1), np.ones(n_ext - 1)], [0, 1], shape=(n_ext - 1, n_ext), format="csr")
    return sp.diags(
        [np.ones(n_ext - 2), -2 * np.ones(n_ext - 2), np.ones(n_ext - 2)],
        [0, 1, 2],
        shape=(n_ext - 2, n_ext),
        format="csr",
    )


def solve_run(
    target: np.ndarray,
    step: np.ndarray,
    before: np.ndarray,
    after: np.ndarray,
    w_pose: float | np.ndarray,
    w_motion: float,
    w_smooth: float,
) -> np.ndarray:
    """Positions (T, 3) minimising the three energies.

    target (T, 3): kernel-regression pose estimate per frame.
    step (T + 1, 3): wanted displacement from the frame before to each frame
      (row 0 is from the last known sample before the run into frame 0, row T from frame
      T - 1 into the first known sample after); NaN rows are ignored.
    before/after (<= BORDER, 3): known samples just outside the run (may be empty).
    w_pose: scalar or (T,) per-frame weight (lower where the neighbours disagree).
    """
    t_len = len(target)
    nb, na = len(before), len(after)
    n_ext = nb + t_len + na
    unknown = np.arange(nb, nb + t_len)
    known = np.r_[np.arange(nb), np.arange(nb + t_len, n_ext)]
    known_vals = np.concatenate([before, after]) if nb + na else np.zeros((0, 3))
    blocks, rhs = [], []

    wp = np.broadcast_to(np.asarray(w_pose, float), (t_len,))
    blocks.append(sp.diags(np.sqrt(wp)) @ sp.eye(t_len, n_ext, nb, format="csr"))
    rhs.append(np.sqrt(wp)[:, None] * target)

    if w_motion > 0 and n_ext >= 2:
        d1 = _difference_rows(n_ext, 1)
        # row j of d1 is x[j+1] - x[j]; step row i is into unknown frame i (ext index nb + i)
        want = np.full((n_ext - 1, 3), np.nan)
        i = np.arange(t_len + 1)
        j = nb - 1 + i
        ok = (j >= 0) & (j <= n_ext - 2)
        want[j[ok]] = step[i[ok]]
        use = np.isfinite(want).all(axis=1)
        touches = np.asarray(abs(d1[:, unknown]).sum(axis=1)).ravel() > 0
        use &= touches
        blocks.append(np.sqrt(w_motion) * d1[use])
        rhs.append(np.sqrt(w_motion) * want[use])

    if w_smooth > 0 and n_ext >= 3:
        d2 = _difference_rows(n_ext, 2)
        touches = np.asarray(abs(d2[:, unknown]).sum(axis=1)).ravel() > 0
        blocks.append(np.sqrt(w_smooth) * d2[touches])
        rhs.append(np.zeros((int(touches.sum()), 3)))

    a = sp.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    if len(known):
        b = b - a[:, known] @ known_vals
    au = a[:, unknown]
    lhs = (au.T @ au).tocsc()
    sol = spsolve(lhs, au.T @ b)
    return np.asarray(sol).reshape(t_len, 3)
