"""How close the poses the prior finds come to the truth: a hindsight bound on its body-part rows.

The target for the prior is 0.6 x the best peer on whole body parts of 2 s and 4 s. Whether
any choice among the k neighbour poses it finds could get there is measured here: the same cases
as ``accuracy.py`` (same seed, leave-one-actor-out priors plus the take's own frames) are filled
with the prior at its defaults, and the neighbours behind each filled frame (placed in the take,
as the 3-D view shows them) are scored against the cut-out truth:

- "mean": their kernel-weighted mean (what the pose term pulls towards);
- "best pose": in every frame, the one neighbour closest to the truth over all the part's
  hidden markers, chosen knowing the answer;
- "best per marker": the same, chosen per marker and frame (a bound no pose of the database
  reaches: it mixes neighbours).

Where even "best pose" misses the target, no weighting of the neighbours found can meet it; a
better fill needs poses the database and the take do not hold.

    python benchmarks/prior_bound.py [--rows "both arms 2 s,left leg 4 s"] [--cases 3]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO.parent))
sys.path.insert(0, str(REPO))

import accuracy  # noqa: E402

from mocapfill_gui.engine.api import FillOptions, GapFill  # noqa: E402
from mocapfill_gui.engine.dispatch import fill_gaps  # noqa: E402

COLUMNS = ("prior", "mean", "best pose", "best per marker")


def scores(cut, fills: list[GapFill]) -> dict[str, float]:
    """Sum of squared errors (over filled samples) of the fill and of the three neighbour choices."""
    out = dict.fromkeys(COLUMNS, 0.0)
    per_frame: dict[int, np.ndarray] = {}  # frame -> (k,) squared error of each neighbour, summed over markers
    for o in fills:
        g, trace = o.gap, o.neighbours
        truth = cut.truth[g.start : g.stop, g.marker]
        poses = trace.poses[:, :, g.marker]  # (n, k, 3)
        d2 = np.sum((poses - truth[:, None]) ** 2, axis=2)
        mean = np.einsum("nk,nkd->nd", trace.weight, poses)
        out["prior"] += float(np.sum((o.values - truth) ** 2))
        out["mean"] += float(np.sum((mean - truth) ** 2))
        out["best per marker"] += float(d2.min(axis=1).sum())
        for i in range(g.frames):
            f = g.start + i
            per_frame[f] = per_frame.get(f, 0.0) + d2[i]
    out["best pose"] = float(sum(v.min() for v in per_frame.values()))
    return out


def main() -> int:
    rows = "both arms 2 s,both arms 4 s,left arm 4 s,left leg 4 s,head 4 s"
    args, rows = accuracy.body_part_args(__doc__.splitlines()[0], rows)
    actors = sorted(set(accuracy.ACTORS[t] for t in accuracy.TEST_TAKES))
    print(f"prior at its defaults, RMSE (mm) pooled (per actor {' / '.join(actors)}), {args.cases * 3} cases a row")
    print("| row | " + " | ".join(COLUMNS) + " | 0.6 x best peer |")
    print("|---|" + "---|" * (len(COLUMNS) + 1))
    for name in rows:
        sums = {c: {a: [0.0, 0] for a in actors} for c in COLUMNS}
        for actor, prior, cut in accuracy.body_part_cases(name, args.cases, args.seed):
            outs = fill_gaps(cut.ctx, cut.gaps, FillOptions(method="prior", prior=prior))
            fills = [o for o in outs if isinstance(o, GapFill) and o.neighbours is not None]
            frames = sum(o.gap.frames for o in fills)
            for c, sq in scores(cut, fills).items():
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
