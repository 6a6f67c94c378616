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
from scipy.linalg import solveh_banded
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


# the difference operators as stencils over the extended run (known samples, unknowns, known samples)
MOTION_STENCIL = (np.array([0, 1]), np.array([-1.0, 1.0]))  # x[j+1] - x[j]
SMOOTH_STENCIL = (np.array([0, 1, 2]), np.array([1.0, -2.0, 1.0]))  # x[j] - 2 x[j+1] + x[j+2]
BANDS = 3  # the normal matrix is pentadiagonal: the diagonal and two above it


def quadratic(run: Run, w_motion: float, w_smooth: float) -> tuple[np.ndarray, np.ndarray]:
    """Normal equations of the run's quadratic energy, E = sum_c x_c'Hx_c - 2 g_c'x_c + const:
    H as its upper bands (BANDS, T) (``bands[d, i]`` = H[i, i + d]) and g (T, 3).

    Every term is a difference stencil over a few consecutive samples, so H is banded and is
    summed here stencil by stencil in numpy: building it as sparse matrix products cost ~10 ms
    per run of scipy.sparse set-up, the most of a prior fill of many short gaps."""
    t_len = run.frames
    nb, na = len(run.before), len(run.after)
    n_ext = nb + t_len + na
    known = np.full((n_ext, 3), np.nan)
    known[:nb] = run.before
    known[nb + t_len :] = run.after
    bands = np.zeros((BANDS, t_len))
    g = np.zeros((t_len, 3))

    wp = np.broadcast_to(np.asarray(run.w_pose, float), (t_len,))
    bands[0] += wp
    g += wp[:, None] * run.target

    def add(stencil: tuple[np.ndarray, np.ndarray], rows: np.ndarray, weight: float, want: np.ndarray) -> None:
        offsets, coeffs = stencil
        ext = rows[:, None] + offsets  # (R, S) extended sample of each stencil entry
        free = (ext >= nb) & (ext < nb + t_len)
        vals = known[np.where(free, 0, ext)]  # the known samples' values (zeros where free)
        vals[free] = 0.0
        resid = want - np.einsum("s,rsc->rc", coeffs, vals)
        for a, (oa, ca) in enumerate(zip(offsets, coeffs)):
            ua = free[:, a]
            g[ext[ua, a] - nb] += weight * ca * resid[ua]
            for b in range(a, len(offsets)):
                both = ua & free[:, b]
                bands[offsets[b] - oa][ext[both, a] - nb] += weight * ca * coeffs[b]

    if w_motion > 0 and n_ext >= 2:
        # row j is x[j+1] - x[j]; step row i is into unknown frame i (ext index nb + i)
        want = np.full((n_ext - 1, 3), np.nan)
        i = np.arange(t_len + 1)
        j = nb - 1 + i
        ok = (j >= 0) & (j <= n_ext - 2)
        want[j[ok]] = run.step[i[ok]]
        rows = np.flatnonzero(np.isfinite(want).all(axis=1))  # every such row touches an unknown
        add(MOTION_STENCIL, rows, w_motion, want[rows])

    if w_smooth > 0 and n_ext >= 3:
        rows = np.arange(n_ext - 2)
        rows = rows[(rows + 2 >= nb) & (rows < nb + t_len)]  # rows touching an unknown
        add(SMOOTH_STENCIL, rows, w_smooth, np.zeros((len(rows), 3)))
    return bands, g


def banded_matrix(parts: list[np.ndarray]) -> sp.csc_matrix:
    """The block-diagonal sparse matrix of several runs' bands (``quadratic``), in solve order."""
    n = sum(p.shape[1] for p in parts)
    diags, at = np.zeros((BANDS, n)), 0
    for p in parts:
        t = p.shape[1]
        for d in range(BANDS):
            k = max(0, t - d)  # a band stops at its run's end: blocks stay apart
            diags[d, at : at + k] = p[d, :k]
        at += t
    upper = [diags[d, : n - d] for d in range(1, BANDS) if n > d]
    offsets = [d for d in range(1, BANDS) if n > d]
    return sp.diags([diags[0], *upper, *upper], [0, *offsets, *(-d for d in offsets)], shape=(n, n), format="csc")


def _solve_bands(bands: np.ndarray, g: np.ndarray) -> np.ndarray:
    """H x = g for one run's symmetric banded H; a singular or indefinite H goes to the sparse LU."""
    t = bands.shape[1]
    upper = np.zeros((BANDS, t))  # LAPACK's upper form: row BANDS - 1 - d holds band d, right-aligned
    for d in range(BANDS):
        if t > d:
            upper[BANDS - 1 - d, d:] = bands[d, : t - d]
    try:
        return solveh_banded(upper, g, check_finite=False)
    except np.linalg.LinAlgError:
        return np.asarray(spsolve(banded_matrix([bands]), g)).reshape(t, 3)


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
    bands, g = quadratic(Run(target, step, before, after, w_pose), w_motion, w_smooth)
    return _solve_bands(bands, g).reshape(len(target), 3)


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
    g = np.concatenate([s[1] for s in systems])
    # the runs are independent until the skeleton couples them: each is solved on its own bands
    x = np.concatenate([_solve_bands(b, gi) for b, gi in systems]).reshape(-1, 3)
    if pairs is not None and len(pairs):
        x = _gauss_newton(x, banded_matrix([s[0] for s in systems]), g, pairs)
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
