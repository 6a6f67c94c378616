"""Minimiser of E_pose + E_motion + E_smooth (+ E_skeleton) for the missing runs of one solve unit.

With the neighbour targets fixed, the first three terms are quadratic in the unknown positions
and each coordinate of each marker decouples (we work in root-local coordinates): one
pentadiagonal system per run, with three right-hand sides, gives their exact optimum. The known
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

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import cho_factor, cho_solve, solveh_banded
from scipy.sparse.linalg import spsolve

from mocapfill_gui.engine.api import Cancelled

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


def finite_run(samples: np.ndarray) -> np.ndarray:
    """The leading samples up to the first missing one (a run's known border samples)."""
    ok = np.isfinite(samples).all(axis=1)
    return samples[: int(np.argmin(ok)) if not ok.all() else len(ok)]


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


def _quadratic_energy(x: np.ndarray, h: sp.csc_matrix | np.ndarray, g: np.ndarray) -> float:
    return float(np.einsum("nc,nc->", x, h @ x) - 2.0 * np.einsum("nc,nc->", g, x))


def solve_unit(
    runs: list[Run],
    w_motion: float,
    w_smooth: float,
    pairs: Pairs | None = None,
    cancel: Callable[[], bool] | None = None,
) -> list[np.ndarray]:
    """Positions (T_i, 3) of every run of a unit; with ``pairs``, refined under the skeleton term.

    Sample ``n`` of the unit is frame ``n - offset_i`` of run ``i``, offsets in the order given.
    ``cancel()`` is asked before each Gauss-Newton step: a unit of hundreds of gaps takes a tenth
    of a second a step, longer than Cancel may wait.
    """
    systems = [quadratic(r, w_motion, w_smooth) for r in runs]
    g = np.concatenate([s[1] for s in systems])
    # the runs are independent until the skeleton couples them: each is solved on its own bands
    x = np.concatenate([_solve_bands(b, gi) for b, gi in systems]).reshape(-1, 3)
    if pairs is not None and len(pairs):
        x = _gauss_newton(x, banded_matrix([s[0] for s in systems]), g, pairs, cancel)
    cuts = np.cumsum([r.frames for r in runs])[:-1]
    return np.split(x, cuts)


DENSE_MAX = 600  # unknowns (3 per sample) up to which Gauss-Newton works on dense matrices


def _spd_solve(lhs: np.ndarray | sp.csc_matrix, rhs: np.ndarray) -> np.ndarray:
    """lhs x = rhs, lhs symmetric positive (semi)definite: dense by Cholesky (the sparse LU if
    Cholesky refuses), sparse by the sparse LU."""
    if isinstance(lhs, np.ndarray):
        try:
            return cho_solve(cho_factor(lhs, check_finite=False), rhs, check_finite=False)
        except np.linalg.LinAlgError:
            lhs = sp.csc_matrix(lhs)
    return np.asarray(spsolve(lhs, rhs))


def _gauss_newton(
    x: np.ndarray, h: sp.csc_matrix, g: np.ndarray, pairs: Pairs, cancel: Callable[[], bool] | None = None
) -> np.ndarray:
    """A few damped Gauss-Newton steps on the joint energy, coordinates interleaved (3n + c).

    Each step's matrix is H (x) I3 plus each active pair's 3 x 3 block u u' (weighted) where its
    samples meet, assembled in one sparse construction: made as the product J'J of a sparse
    Jacobian it cost most of a short unit's solve in scipy.sparse overhead."""
    n = len(x)
    dense = 3 * n <= DENSE_MAX  # a short unit: scipy.sparse's set-up would cost more than the sums
    if dense:
        h = h.toarray()
        h3 = np.kron(h, np.eye(3))
        fixed_part: tuple[np.ndarray, ...] = (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    else:
        coo = sp.kron(h, sp.eye(3), format="coo")
        fixed_part = (coo.row, coo.col, coo.data)
    g3 = g.ravel()
    energy = _quadratic_energy(x, h, g) + _skeleton_energy(x, pairs)
    sw = np.sqrt(pairs.weight)
    moving = pairs.b >= 0
    ia = 3 * pairs.a[:, None] + np.arange(3)  # (P, 3) unknowns of each pair's own sample
    ib = 3 * np.maximum(pairs.b, 0)[:, None] + np.arange(3)  # ... and of its partner where that moves
    for _ in range(GN_STEPS):
        if cancel is not None and cancel():
            raise Cancelled()
        other = np.where(moving[:, None], x[np.maximum(pairs.b, 0)], pairs.fixed)
        diff = x[pairs.a] - other
        dist = np.linalg.norm(diff, axis=1)
        out = _outside(dist, pairs)
        ok = (dist > MIN_DISTANCE) & (out != 0)  # inside its band a pair is inactive
        u = np.where(ok[:, None], diff / np.maximum(dist, MIN_DISTANCE)[:, None], 0.0)
        r0 = np.where(ok, out, 0.0) * sw
        ju = u * sw[:, None]  # d r / d x_a; the partner gets the negative
        x0 = x.ravel()
        resid = (ju * x0[ia]).sum(axis=1) - np.where(moving, (ju * x0[ib]).sum(axis=1), 0.0) - r0
        both = ok & moving
        block = ju[ok][:, :, None] * ju[ok][:, None, :]  # (active, 3, 3)
        cross = ju[both][:, :, None] * ju[both][:, None, :]
        r_parts = [fixed_part[0], np.broadcast_to(ia[ok][:, :, None], block.shape).ravel()]
        c_parts = [fixed_part[1], np.broadcast_to(ia[ok][:, None, :], block.shape).ravel()]
        v_parts = [fixed_part[2], block.ravel()]
        for rr, cc, sign in ((ib, ib, 1.0), (ia, ib, -1.0), (ib, ia, -1.0)):
            r_parts.append(np.broadcast_to(rr[both][:, :, None], cross.shape).ravel())
            c_parts.append(np.broadcast_to(cc[both][:, None, :], cross.shape).ravel())
            v_parts.append(sign * cross.ravel())
        lhs: np.ndarray | sp.csc_matrix
        if dense:
            lhs = h3.copy()
            np.add.at(lhs, (np.concatenate(r_parts), np.concatenate(c_parts)), np.concatenate(v_parts))
        else:
            lhs = sp.csc_matrix(
                (np.concatenate(v_parts), (np.concatenate(r_parts), np.concatenate(c_parts))), shape=(3 * n, 3 * n)
            )
        rhs = g3.copy()
        np.add.at(rhs, ia[ok].ravel(), (ju[ok] * resid[ok, None]).ravel())
        np.add.at(rhs, ib[both].ravel(), (-ju[both] * resid[both, None]).ravel())
        proposal = _spd_solve(lhs, rhs)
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
