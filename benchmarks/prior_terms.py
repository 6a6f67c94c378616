"""What each term of the prior's energy is worth: the solve against the plain kernel average.

Why could a plain kernel-weighted average of the k nearest normalised poses (no solve)
beat the prior's solve on the left leg? This fills the same cut body parts (the cases of
``accuracy.py``, same seed, leave-one-actor-out priors) with the prior under variants of its
energy and prints RMSE (mm) pooled and per test actor. "kernel average" keeps the neighbours,
their alignment onto the anchors and the actor offset, and drops the motion, smoothness and
skeleton terms and the border taper, so the fill is the neighbours' weighted mean pose.

    python benchmarks/prior_terms.py [--rows "left leg 1 s,left leg 2 s"] [--cases 3]
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO.parent))
sys.path.insert(0, str(REPO))

import accuracy  # noqa: E402

from mocapfill_gui.engine.api import FillOptions  # noqa: E402
from mocapfill_gui.engine.evaluation import evaluate  # noqa: E402


def variants() -> dict[str, dict]:
    pt = FillOptions().prior_tuning
    plain = dict(w_motion=0.0, w_smooth=0.0, w_skeleton=0.0)
    return {
        "solve (defaults)": {},
        "solve without motion term": dict(w_motion=0.0),
        "solve without border taper": dict(prior_tuning=dataclasses.replace(pt, taper_frames=0.0)),
        "solve, smoothness 100": dict(w_smooth=100.0),
        "solve, pose weight 10": dict(w_pose=10.0),
        "solve, neighbours translated only": dict(prior_tuning=dataclasses.replace(pt, align="translate")),
        "solve, k 8": dict(k=8),
        "solve, k 64": dict(k=64),
        "kernel average": dict(plain, prior_tuning=dataclasses.replace(pt, taper_frames=0.0)),
        "kernel average, unaligned, no offset": dict(
            plain, prior_tuning=dataclasses.replace(pt, taper_frames=0.0, align="none", offset=False)
        ),
        "kernel average, k 8": dict(plain, k=8, prior_tuning=dataclasses.replace(pt, taper_frames=0.0)),
    }


def main() -> int:
    args, rows = accuracy.body_part_args(__doc__.splitlines()[0], "left leg 1 s,left leg 2 s,both arms 2 s")
    table = variants()
    results: dict[str, dict[str, list]] = {v: {r: [] for r in rows} for v in table}
    for name in rows:
        for actor, prior, cut in accuracy.body_part_cases(name, args.cases, args.seed):
            for v, kw in table.items():
                s = evaluate(cut, FillOptions(method="prior", prior=prior, self_prior=True, **kw))
                results[v][name].append((s.rmse, s.filled, s.removed, actor))
        print(f"  done: {name}", file=sys.stderr, flush=True)
    actors = sorted({c[3] for per in results.values() for cases in per.values() for c in cases})
    print(f"prior, RMSE (mm) pooled (per actor {' / '.join(actors)}), {args.cases * 3} cases a row")
    print("| variant | " + " | ".join(rows) + " |")
    print("|---|" + "---|" * len(rows))
    for v in table:
        cells = []
        for r in rows:
            per = " / ".join(f"{accuracy._pooled([c for c in results[v][r] if c[3] == a])[0]:.0f}" for a in actors)
            cells.append(f"{accuracy._pooled(results[v][r])[0]:.1f} ({per})")
        print(f"| {v} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
