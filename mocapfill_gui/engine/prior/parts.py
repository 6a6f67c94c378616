"""Body parts of a solve unit, each also searched on its own neighbours, as a test finds best.

The whole-pose search asks for database poses whose every visible marker matches: for a hidden
arm, the legs, the other arm and the trunk, seen from the pelvis. The k poses it finds agree on
those and may scatter on the arm. So the markers to fill are split into parts (connected by the
take's own ties: a hidden left and right arm are two parts, a head one; ``split``), and for each
part other searches are tried: on the visible markers most rigidly tied to it only (the 6, 12,
24 first), and seen from the frame of the segment it hangs from (``frames``: an arm from the
thorax, where the spine's bend no longer counts). Which one finds the part best is measured on
the take's own frames where the part is seen (``choose_search``), each searched, as the fill
searches, among the rows of the database the fill uses: the prior files and the take's own
frames (an even sample of them all, so each source in the share the fill meets it in), with
the take's own rows nearer in time than half the gap left out, as the real gap's frames are,
and the k found are scored against the part's real position. (A test among the take's own
frames alone measured another search than the fill's: on the demo, whose visible legs tell the
prior files where the hidden forearms are, it rated an arm's own search 44.9 mm against the
whole pose's 106.3, and the both-arms fill was 25.2 mm against the whole pose's 9.9 alone;
this test rates them 25.6 against 45.7, the fill 17.0 mm. The whole pose still loses the test
where the wave starts and stops, which the legs do not tell and the gap does not hold.) The
best of eight searches scored on the same test frames wins by chance too, so the winner is used
only where its gain over the whole pose, frame by frame, is more than ``CONFIDENCE`` standard
errors of that gain (without it, the head hidden 4 s went 39.8 -> 40.5 mm against the whole
pose alone on benchmarks/accuracy.py's 9 cases a row, its own search winning the test by
between one and two standard errors). A lone marker (``MIN_MARKERS``) keeps the whole-pose
search, aligned on its nearest rigid anchors: its own search's test and index doubled auto's
time for a one-marker gap. The part's pose target is then the winner's estimate blended with
the whole-pose search's, each weighted by 1 / its test error squared, so the whole-pose search
keeps what it is best at and a winner by a hair takes only half.

Measured on benchmarks/accuracy.py's cases (9 a row, leave-one-actor-out, RMSE mm, the whole
pose alone -> this; benchmarks/README.md has every row): prior left arm 1/2/4 s 143.3/168.5/165.2
-> 129.3/168.2/163.4, both arms 1/2/4 s 145.2/167.1/196.4 -> 140.7/167.1/197.3, left leg 1/2/4 s
149.1/162.3/159.3 -> 133.7/149.9/147.3, head level, scattered 66.0 -> 63.5. Without the part
frames (the same test over the pelvis-frame searches only) the arms gained less; with the winner
alone instead of the blend, some rows lost (left arm 2 s 200.6, both arms 4 s 213.4, with an
earlier test): the test picks the better search most of the time, not always.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mocapfill_gui.engine.caching import BuildCache
from mocapfill_gui.engine.prior import frames
from mocapfill_gui.engine.prior import neighbours as nb
from mocapfill_gui.engine.prior.database import PriorDatabase
from mocapfill_gui.engine.prior.distances import DistanceModel
from mocapfill_gui.engine.prior.estimate import Estimate, Prepared
from mocapfill_gui.engine.prior.resolve import OWN_FRAMES

MIN_MARKERS = 2  # a part of fewer markers is searched on the whole pose alone (module docstring)
SIZES = (6, 12, 24)  # visible markers nearest the part a search is tried on, besides all of them
TEST_QUERIES = 100  # the take's own frames each search is tested on ...
TEST_POOL = 6000  # ... among at most this many rows of the database the fill searches
CONFIDENCE = 2.0  # standard errors the winner's mean gain over the whole pose must exceed
_POOLS: BuildCache[tuple, tuple[np.ndarray, np.ndarray]] = BuildCache(max_items=64)
MIN_QUERY_FRAMES = 200  # fewer take frames with the part and its features seen: the whole-pose search alone


def split(model: DistanceModel, targets: list[int]) -> list[list[int]]:
    """``targets`` (database columns) in parts, in the order of their first member: connected
    through pairs that are each other's partners in the take's distance model (a limb's markers
    are; a hand and the other shoulder may be one-sidedly, through the trunk, and are not)."""
    parent = {c: c for c in targets}

    def root(c: int) -> int:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    for c in targets:
        for j, _, _ in model.pairs_for(c):
            if j in parent and any(i == c for i, _, _ in model.pairs_for(j)):
                parent[root(j)] = root(c)
    parts: dict[int, list[int]] = {}
    for c in targets:
        parts.setdefault(root(c), []).append(c)
    return list(parts.values())


@dataclass(frozen=True)
class PartSearch:
    """How one part is searched: on ``features``, seen from the pelvis or (``frame``, anchor
    columns) from the segment it hangs from. ``error`` is that search's test error, ``whole_error``
    the whole-pose search's on the same test; ``whole``: the whole-pose search won (or nothing
    could be tested) and is used alone."""

    features: tuple[int, ...]
    frame: tuple[int, ...] = ()
    error: float = float("nan")
    whole_error: float = float("nan")
    whole: bool = False

    @property
    def weight(self) -> float:
        """The part search's share of the blend (1 / error^2 against the whole-pose search's)."""
        if self.whole:
            return 0.0
        mine, other = 1.0 / max(self.error, 1e-6) ** 2, 1.0 / max(self.whole_error, 1e-6) ** 2
        return mine / (mine + other)


def columns_of(est: Estimate, idx: list[int]) -> Estimate:
    """``est`` for its markers at ``idx`` only (the same neighbours)."""
    if idx == list(range(est.pose.shape[1])):
        return est
    return replace(est, pose=est.pose[:, idx], vel=est.vel[:, idx], spread=est.spread[:, idx])


def blend(part: Estimate, whole: Estimate, search: PartSearch) -> Estimate:
    """The part search's estimate blended with the whole-pose search's (of the same markers and
    frames), by ``search.weight``. The neighbours it names (for the review) are the heavier one's."""
    a = search.weight
    named = part if a >= 0.5 else whole
    return replace(
        named,
        pose=a * part.pose + (1 - a) * whole.pose,
        vel=a * part.vel + (1 - a) * whole.vel,
        spread=a * part.spread + (1 - a) * whole.spread,
    )


def choose_search(
    p: Prepared, part: list[int], ordered: list[int], span: int, k: int, tau: float, n_frame: int
) -> PartSearch:
    """The search that finds ``part`` best in the take's own frames, searched among the rows of
    the database the fill searches (module docstring).

    ``ordered``: the visible markers, most rigidly tied to the part first; each prefix of it
    (``SIZES``, and all of it: the whole-pose search) is tried seen from the pelvis and from the
    frame of its first ``n_frame`` markers. ``span``: the unit's length in frames."""
    whole = PartSearch(tuple(ordered), whole=True)
    sizes = sorted({n for n in SIZES if n < len(ordered)} | {len(ordered)})
    cols = list(ordered) + list(part)
    seen = np.flatnonzero(p.known()[:, cols].all(axis=1))
    if seen.size < MIN_QUERY_FRAMES or len(ordered) < n_frame:
        return whole
    queries = seen[np.unique(np.linspace(0, seen.size - 1, min(seen.size, TEST_QUERIES)).astype(int))]
    rows, own_frame = _pool(p.db, cols)
    # the held-out frames are never their own neighbours: the take's rows as near as the gap's middle are out
    far = ~((own_frame[None] >= 0) & (np.abs(queries[:, None] - own_frame[None]) <= max(span // 2, 1)))
    k = int(min(k, far.sum(axis=1).min()))
    if k < 1:
        return whole
    # neighbours of another body size are scaled to the take's, as the fill's regression does
    size = (nb.size_factor(p.db.row_scale(rows)) / nb.size_factor(p.body))[:, None, None]
    pool_pose, pool_vel = p.db.gather(rows, cols, "pose") * size, p.db.gather(rows, cols, "vel") * size
    q_pose = p.local[queries][:, cols].astype(np.float32)
    q_vel = p.vel[queries][:, cols].astype(np.float32)
    at = list(range(n_frame))  # the anchors: the first n_frame of ``ordered``, the first of ``cols``
    ref = frames.reference(pool_pose[:, at])
    placed, q_placed = (_placed(x, v, ref, at) for x, v in ((pool_pose, pool_vel), (q_pose, q_vel)))
    # the fill aligns every neighbour onto the query's anchors: its error is the part's in their frame
    mine = list(range(len(ordered), len(cols)))
    truth, want = placed[0][:, mine], q_placed[0][:, mine]
    errors: dict[tuple[tuple[int, ...], tuple[int, ...]], np.ndarray] = {}
    for frame in ((), tuple(ordered[:n_frame])):
        (xp, xv), (qp, qv) = (placed, q_placed) if frame else ((pool_pose, pool_vel), (q_pose, q_vel))
        # per-marker features (position, tau x velocity): squared distances add up over markers,
        # so each longer prefix adds only its new markers' share
        each = _per_marker(xp[:, : len(ordered)], xv[:, : len(ordered)], tau)
        q_each = _per_marker(qp[:, : len(ordered)], qv[:, : len(ordered)], tau)
        d2 = np.where(far, np.float32(0.0), np.float32(np.inf))  # a row kept out stays infinitely far
        done = 0
        for n in sizes:
            x = each[:, done:n].reshape(len(rows), -1)
            q = q_each[:, done:n].reshape(len(queries), -1)
            d2 += (q * q).sum(axis=1)[:, None] + (x * x).sum(axis=1)[None] - 2.0 * (q @ x.T)
            done = n
            errors[tuple(ordered[:n]), frame] = _tested(d2, 2 * n, truth, want, k)
    (best, frame), err = min(errors.items(), key=lambda kv: _rms(kv[1]))
    whole_err = errors[tuple(ordered), ()]
    # the best of several searches on the same test frames wins by chance too: it is used only
    # where it beats the whole pose by more than the test frames' scatter says chance would
    gain = whole_err - err
    sure = gain.mean() > CONFIDENCE * gain.std() / np.sqrt(gain.size)
    return PartSearch(best, frame, _rms(err), _rms(whole_err), not sure or (best == tuple(ordered) and not frame))


def _pool(db: PriorDatabase, cols: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The database rows the test searches: at most ``TEST_POOL`` of those with every one of
    ``cols``, evenly over all of it (prior files and the take's own frames in the share the fill
    finds them in), and for each the take's frame it is (-1: a prior file's). Kept per database
    and columns: on a million-frame database finding them took most of a warm fill's test."""
    key = (db.key(), tuple(sorted(set(cols))), TEST_POOL)
    return _POOLS.get(key, lambda: _find_pool(db, cols))


def _find_pool(db: PriorDatabase, cols: list[int]) -> tuple[np.ndarray, np.ndarray]:
    eligible = nb.eligible_rows(db, tuple(sorted(set(cols))))
    rows = eligible[np.unique(np.linspace(0, eligible.size - 1, min(eligible.size, TEST_POOL)).astype(np.int64))]
    own_frame = np.full(rows.size, -1, np.int64)
    if rows.size:
        ci, fr = db.locate(rows)
        own = np.array([c.sha256.startswith(OWN_FRAMES) for c in db.chunks], bool)[ci]
        own_frame[own] = fr[own]
    return rows, own_frame


def _placed(pose: np.ndarray, vel: np.ndarray, ref: np.ndarray, at: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """``pose`` and ``vel`` (n, M, 3) float32 in the frame of their markers ``at`` fitted onto
    ``ref`` (the fit in float64, the products in float32: the pool's are most of the test's time)."""
    rot, tr = frames.fit(pose[:, at].astype(np.float64), ref)
    placed, moved = frames.apply(pose, vel, rot.astype(np.float32), tr.astype(np.float32))
    return placed, moved


def _per_marker(pose: np.ndarray, vel: np.ndarray, tau: float) -> np.ndarray:
    """(n, F, 6) float32 features per marker: position, then tau x velocity (``neighbours``' terms)."""
    return np.concatenate([pose, np.float32(tau) * vel], axis=2, dtype=np.float32)


def _rms(sq: np.ndarray) -> float:
    return float(np.sqrt(sq.mean()))


def _tested(d2: np.ndarray, markers: int, truth: np.ndarray, want: np.ndarray, k: int) -> np.ndarray:
    """(Q,) mean squared error per test frame of the kernel mean of its k nearest parts, by
    squared feature distances ``d2`` (Q, N; infinite for rows kept out) over ``markers``
    features (as ``query`` counts them)."""
    nn = np.argpartition(d2, k - 1, axis=1)[:, :k]
    dn = np.maximum(np.take_along_axis(d2, nn, axis=1), 0.0)  # rounding makes a pose's own distance -0.01
    order = np.argsort(dn, axis=1)
    nn, dn = np.take_along_axis(nn, order, axis=1), np.take_along_axis(dn, order, axis=1)
    w = nb.kernel_weights(np.sqrt(dn / max(markers, 1)).astype(np.float64))
    guess = np.einsum("qk,qksc->qsc", w, truth[nn])
    return ((guess - want) ** 2).sum(axis=2).mean(axis=1)
