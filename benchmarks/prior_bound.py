"""How close the poses the prior finds come to the truth: a hindsight bound on its body-part rows.

The target for the prior is 0.6 x the best peer on whole body parts of 2 s and 4 s. Whether
any choice among the k neighbour poses it finds could get there is measured here: the same cases
as ``accuracy.py`` (same seed, leave-one-actor-out priors plus the take's own frames) are filled
with the prior twice, with the whole-pose search alone (``PriorTuning.parts`` off, the prior before
body parts were searched on their own) and at its defaults, and the neighbours behind each filled
frame (placed in the take, as the 3-D view shows them) are scored against the cut-out truth:

- "prior, whole pose" and "prior": the two fills;
- "mean": the whole-pose search's neighbours' kernel-weighted mean (what its pose term pulls to);
- "best pose": in every frame, the one of those neighbours closest to the truth over all the
  part's hidden markers, chosen knowing the answer; "best pose, parts": the same among the
  neighbours the default prior names (each part's heavier search, prior/parts.py);
- "best per marker": the same, chosen per marker and frame (a bound no pose of the database
  reaches: it mixes neighbours);
- "best database pose": in every frame, the one pose of the whole database (the other actors'
  takes and the take's own frames), root-normalised, closest to the truth over the part's
  markers, knowing the answer. With thousands of poses to pick from per frame it also picks
  near-misses by chance, so it is an optimistic bound on what any search of these poses finds.

Where even "best pose" misses the target, no weighting of the neighbours found can meet it; where
"best database pose" does not, a better fill needs poses the database and the take do not hold.

    python benchmarks/prior_bound.py [--rows "both arms 2 s,left leg 4 s"] [--cases 3]
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO.parent))
sys.path.insert(0, str(REPO))

import accuracy  # noqa: E402

from mocapfill_gui.engine.api import FillOptions, GapFill  # noqa: E402
from mocapfill_gui.engine.dispatch import fill_gaps  # noqa: E402
from mocapfill_gui.engine.prior.fill import prepare  # noqa: E402
from mocapfill_gui.engine.prior.normalise import RootFrames, normalise  # noqa: E402
from mocapfill_gui.engine.prior.resolve import resolve_prior  # noqa: E402

COLUMNS = (
    "prior, whole pose",
    "prior",
    "mean",
    "best pose",
    "best pose, parts",
    "best per marker",
    "best database pose",
)
DB_BLOCK = 20_000  # database poses compared with the gap's frames at once


def _neighbours(cut, fills: list[GapFill]) -> tuple[float, float, float, float]:
    """Sums of squared errors of the fill, the neighbours' mean, the best pose per frame and the
    best neighbour per marker and frame."""
    fill = mean = per_marker = 0.0
    per_frame: dict[int, np.ndarray] = {}  # frame -> (k,) squared error of each neighbour, summed over markers
    for o in fills:
        g, trace = o.gap, o.neighbours
        truth = cut.truth[g.start : g.stop, g.marker]
        poses = trace.poses[:, :, g.marker]  # (n, k, 3)
        d2 = np.sum((poses - truth[:, None]) ** 2, axis=2)
        fill += float(np.sum((o.values - truth) ** 2))
        mean += float(np.sum((np.einsum("nk,nkd->nd", trace.weight, poses) - truth) ** 2))
        per_marker += float(d2.min(axis=1).sum())
        for i in range(g.frames):
            f = g.start + i
            per_frame[f] = per_frame.get(f, 0.0) + d2[i]
    best = float(sum(v.min() for v in per_frame.values()))
    return fill, mean, best, per_marker


def _best_database_pose(cut, prior) -> float:
    """Sum of squared errors (take's units) of the best database pose per gap frame over the cut's markers."""
    opts = FillOptions(method="prior", prior=prior)
    db = resolve_prior(prior, cut.ctx, opts)
    p = prepare(cut.ctx, db, cut.gaps, opts)
    cols = [int(np.flatnonzero(p.take_col == g.marker)[0]) for g in cut.gaps]
    a, b = min(g.start for g in cut.gaps), max(g.stop for g in cut.gaps)
    world = cut.truth[a:b][:, [g.marker for g in cut.gaps]] * p.scale
    truth = normalise(world, RootFrames(p.root.rotation[a:b], p.root.origin[a:b], p.root.measured[a:b]))
    t = truth.reshape(b - a, -1)
    best = np.full(b - a, np.inf)
    for chunk in db.chunks:
        pose = np.asarray(chunk.pose[:, cols], np.float64).reshape(chunk.n_frames, -1)
        pose = pose[np.isfinite(pose).all(axis=1)]
        for lo in range(0, len(pose), DB_BLOCK):
            q = pose[lo : lo + DB_BLOCK]
            # |t - q|^2 by products: a (frames, block) matrix, never (frames, block, markers, 3)
            d2 = (t * t).sum(axis=1)[:, None] + (q * q).sum(axis=1)[None] - 2.0 * (t @ q.T)
            best = np.minimum(best, np.maximum(d2, 0.0).min(axis=1))
    return float(best.sum()) / p.scale**2


def main() -> int:
    rows = "both arms 2 s,both arms 4 s,left arm 4 s,left leg 4 s,head 4 s"
    args, rows = accuracy.body_part_args(__doc__.splitlines()[0], rows)
    actors = sorted(set(accuracy.ACTORS[t] for t in accuracy.TEST_TAKES))
    print(f"RMSE (mm) pooled (per actor {' / '.join(actors)}), {args.cases * 3} cases a row")
    print("| row | " + " | ".join(COLUMNS) + " | 0.6 x best peer |")
    print("|---|" + "---|" * (len(COLUMNS) + 1))
    whole_pose = dataclasses.replace(FillOptions().prior_tuning, parts=False)
    for name in rows:
        sums = {c: {a: [0.0, 0] for a in actors} for c in COLUMNS}
        for actor, prior, cut in accuracy.body_part_cases(name, args.cases, args.seed):
            got = {}
            for key, tuning in (("whole", whole_pose), ("parts", FillOptions().prior_tuning)):
                outs = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", prior=prior, prior_tuning=tuning))
                got[key] = _neighbours(cut, [o for o in outs if isinstance(o, GapFill) and o.neighbours is not None])
            frames = sum(g.frames for g in cut.gaps)
            values = dict(zip(("prior, whole pose", "mean", "best pose", "best per marker"), got["whole"]))
            values.update({"prior": got["parts"][0], "best pose, parts": got["parts"][2]})
            values["best database pose"] = _best_database_pose(cut, prior)
            for c, sq in values.items():
                sums[c][actor][0] += sq
                sums[c][actor][1] += frames
        cells = []
        for c in COLUMNS:
            per = sums[c]
            pooled = np.sqrt(sum(v[0] for v in per.values()) / max(1, sum(v[1] for v in per.values())))
            each = " / ".join(f"{np.sqrt(v[0] / max(v[1], 1)):.0f}" for v in per.values())
            cells.append(f"{pooled:.1f} ({each})")
        peer = accuracy.PEERS.get(name)
        target = f"{0.6 * min(peer):.1f}" if peer else ""
        print(f"| {name} | " + " | ".join(cells) + f" | {target} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
