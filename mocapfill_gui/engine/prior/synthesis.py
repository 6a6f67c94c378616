"""Minimiser of E_pose + E_motion + E_smooth (+ E_skeleton) for the missing runs of one solve unit.

With the neighbour targets fixed, the first three terms are quadratic in the unknown positions
and each coordinate of each marker decouples (we work in root-local coordinates): one sparse
banded system per run, with three right-hand sides, gives their exact optimum. The known
samples on either side enter as fixed values of the same difference operators, so the fill
joins the real data without a jump in position or velocity.

E_skeleton keeps each filled marker at its learned distances from the markers on its own and
the adjacent segments (``distances.DistanceModel``): sum over pairs and frames of
(distance outside its band / sd)^2, the band being the central part of the distances seen
(its mean for a rigid pair, a range across a joint). Distances are not linear in the positions,
so the quadratic optimum is refined by a few Gauss-Newton steps on the joint system of all runs of the unit
(the term couples coordinates, and markers filled together), each step accepted only if it
lowers the total energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

BORDER = 2  # fixed samples used on each side (enough for second differences)
GN_STEPS = 4  # Gauss-Newton refinements of the skeleton term
MIN_DISTANCE = 1e-6  # mm; below this a pair's direction is undefined and it is skipped


@dataclass
class Run:
    """One marker's missing run: what the quadratic terms pull it towards.

    target (T, 3): pose target per frame; step (T + 1, 3): wanted displacement into each
    frame (row 0 from the last known sample before the run, row T into the first known one
    after; NaN rows are ignored); before/after (<= BORDER, 3): known samples just outside
    (may be empty); w_pose: scalar or (T,) per-frame weight.
    """

    target: np.ndarray
    step: np.ndarray
    before: np.ndarray
    after: np.ndarray
    w_pose: float | np.ndarray

    @property
    def frames(self) -> int:
        return int(len(self.target))


@dataclass
class Pairs:
    """Distance constraints of a unit, one row per (pair, frame).

    ``a`` indexes an unknown sample (run offset + frame); ``b`` another unknown sample or -1,
    in which case ``fixed`` holds the known partner position.
    """

    a: np.ndarray  # (P,) int
    b: np.ndarray  # (P,) int, -1 = fixed partner
    fixed: np.ndarray  # (P, 3)
    low: np.ndarray  # (P,) mm: distances inside [low, high] cost nothing
    high: np.ndarray  # (P,) mm
    weight: np.ndarray  # (P,) 1 / sd^2, times w_skeleton

    def __len__(self) -> int:
        return int(self.a.size)


def _difference_rows(n_ext: int, order: int) -> sp.csr_matrix:
    if order == 1:
        return sp.diags([-np.ones(n_ext - 1), np.ones(n_ext - 1)], [0, 1], shape=(n_ext - 1, n_ext), format="csr")
    return sp.diags(
        [np.ones(n_ext - 2), -2 * np.ones(n_ext - 2), np.ones(n_ext - 2)],
        [0, 1, 2],
        shape=(n_ext - 2, n_ext),
        format="csr",
    )


def quadratic(run: Run, w_motion: float, w_smooth: float) -> tuple[sp.csc_matrix, np.ndarray]:
    """Normal equations (H (T, T), g (T, 3)) of the run's quadratic energy: E = sum_c x_c'Hx_c - 2 g_c'x_c + const."""
    t_len = run.frames
    nb, na = len(run.before), len(run.after)
    n_ext = nb + t_len + na
    unknown = np.arange(nb, nb + t_len)
    known = np.r_[np.arange(nb), np.arange(nb + t_len, n_ext)]
    known_vals = np.concatenate([run.before, run.after]) if nb + na else np.zeros((0, 3))
    blocks, rhs = [], []

    wp = np.broadcast_to(np.asarray(run.w_pose, float), (t_len,))
    blocks.append(sp.diags(np.sqrt(wp)) @ sp.eye(t_len, n_ext, nb, format="csr"))
    rhs.append(np.sqrt(wp)[:, None] * run.target)

    if w_motion > 0 and n_ext >= 2:
        d1 = _difference_rows(n_ext, 1)
        # row j of d1 is x[j+1] - x[j]; step row i is into unknown frame i (ext index nb + i)
        want = np.full((n_ext - 1, 3), np.nan)
        i = np.arange(t_len + 1)
        j = nb - 1 + i
        ok = (j >= 0) & (j <= n_ext - 2)
        want[j[ok]] = run.step[i[ok]]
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
    return (au.T @ au).tocsc(), np.asarray(au.T @ b)


def solve_run(
    target: np.ndarray,
    step: np.ndarray,
    before: np.ndarray,
    after: np.ndarray,
    w_pose: float | np.ndarray,
    w_motion: float,
    w_smooth: float,
) -> np.ndarray:
    """Positions (T, 3) minimising the three quadratic energies of one run (see ``Run``)."""
    h, g = quadratic(Run(target, step, before, after, w_pose), w_motion, w_smooth)
    return np.asarray(spsolve(h, g)).reshape(len(target), 3)


def _outside(d: np.ndarray, pairs: Pairs) -> np.ndarray:
    """How far each distance lies outside its band (0 inside)."""
    return d - np.clip(d, pairs.low, pairs.high)


def _skeleton_energy(x: np.ndarray, pairs: Pairs) -> float:
    other = np.where(pairs.b[:, None] >= 0, x[np.maximum(pairs.b, 0)], pairs.fixed)
    d = np.linalg.norm(x[pairs.a] - other, axis=1)
    return float((pairs.weight * _outside(d, pairs) ** 2).sum())


def _quadratic_energy(x: np.ndarray, h: sp.csc_matrix, g: np.ndarray) -> float:
    return float(np.einsum("nc,nc->", x, h @ x) - 2.0 * np.einsum("nc,nc->", g, x))


def solve_unit(runs: list[Run], w_motion: float, w_smooth: float, pairs: Pairs | None = None) -> list[np.ndarray]:
    """Positions (T_i, 3) of every run of a unit; with ``pairs``, refined under the skeleton term.

    Sample ``n`` of the unit is frame ``n - offset_i`` of run ``i``, offsets in the order given.
    """
    systems = [quadratic(r, w_motion, w_smooth) for r in runs]
    h = sp.block_diag([s[0] for s in systems], format="csc")
    g = np.concatenate([s[1] for s in systems])
    x = np.asarray(spsolve(h, g)).reshape(-1, 3)
    if pairs is not None and len(pairs):
        x = _gauss_newton(x, h, g, pairs)
    cuts = np.cumsum([r.frames for r in runs])[:-1]
    return np.split(x, cuts)


def _gauss_newton(x: np.ndarray, h: sp.csc_matrix, g: np.ndarray, pairs: Pairs) -> np.ndarray:
    """A few damped Gauss-Newton steps on the joint energy, coordinates interleaved (3n + c)."""
    n = len(x)
    h3 = sp.kron(h, sp.eye(3), format="csc")
    g3 = g.ravel()
    energy = _quadratic_energy(x, h, g) + _skeleton_energy(x, pairs)
    p = len(pairs)
    rows = np.arange(p)
    sw = np.sqrt(pairs.weight)
    for _ in range(GN_STEPS):
        other = np.where(pairs.b[:, None] >= 0, x[np.maximum(pairs.b, 0)], pairs.fixed)
        diff = x[pairs.a] - other
        dist = np.linalg.norm(diff, axis=1)
        out = _outside(dist, pairs)
        ok = (dist > MIN_DISTANCE) & (out != 0)  # inside its band a pair is inactive
        u = np.where(ok[:, None], diff / np.maximum(dist, MIN_DISTANCE)[:, None], 0.0)
        r0 = np.where(ok, out, 0.0) * sw
        ju = u * sw[:, None]  # d r / d x_a; the partner gets the negative
        cols_a = (3 * pairs.a[:, None] + np.arange(3)).ravel()
        jr = [np.repeat(rows, 3)]
        jc = [cols_a]
        jv = [ju.ravel()]
        moving = pairs.b >= 0
        if moving.any():
            jr.append(np.repeat(rows[moving], 3))
            jc.append((3 * pairs.b[moving][:, None] + np.arange(3)).ravel())
            jv.append(-ju[moving].ravel())
        jac = sp.csr_matrix((np.concatenate(jv), (np.concatenate(jr), np.concatenate(jc))), shape=(p, 3 * n))
        x0 = x.ravel()
        lhs = (h3 + jac.T @ jac).tocsc()
        rhs = g3 + jac.T @ (jac @ x0 - r0)
        proposal = np.asarray(spsolve(lhs, rhs))
        step = proposal - x0
        for _ in range(5):  # backtrack until the energy drops
            trial = (x0 + step).reshape(n, 3)
            e = _quadratic_energy(trial, h, g) + _skeleton_energy(trial, pairs)
            if e < energy:
                break
            step *= 0.5
        else:
            return x
        converged = energy - e < 1e-6 * max(energy, 1.0)
        x, energy = trial, e
        if converged:
            break
    return x
