"""What each term of the prior's energy is worth: the solve against the plain kernel average.

Issue 9 asked why a plain kernel-weighted average of the k nearest normalised poses (no solve)
could beat the prior's solve on the left leg. This fills the same cut body parts (the cases of
``accuracy.py``, same seed, leave-one-actor-out priors) with the prior under variants of its
energy and prints RMSE (mm) pooled and per test actor. "kernel average" keeps the neighbours,
their alignment onto the anchors and the actor offset, and drops the motion, smoothness and
skeleton terms and the border taper, so the fill is the neighbours' weighted mean pose.

    python benchmarks/prior_terms.py [--rows "left leg 1 s,left leg 2 s"] [--cases 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import zlib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO.parent))
sys.path.insert(0, str(REPO))

import accuracy  # noqa: E402

from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions  # noqa: E402
from mocapfill_gui.engine.evaluation import BODY_PARTS, cut_markers, evaluate, labelled_only  # noqa: E402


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
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default="left leg 1 s,left leg 2 s,both arms 2 s")
    ap.add_argument("--cases", type=int, default=3, help="cases per test take per row")
    ap.add_argument("--seed", type=int, default=2011)
    args = ap.parse_args()
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    for r in rows:
        if r.rsplit(" ", 2)[0] not in BODY_PARTS:
            ap.error(f"{r!r} is not a body-part row (one of {', '.join(BODY_PARTS)} with 1/2/4 s)")
    table = variants()
    results: dict[str, dict[str, list]] = {v: {r: [] for r in rows} for v in table}
    takes: dict[str, FillContext] = {}
    for name in rows:
        part, seconds = name.rsplit(" ", 2)[0], float(name.split()[-2])
        for ti, t in enumerate(accuracy.TEST_TAKES):
            path = str(accuracy.TAKES / t)
            prior = [str(accuracy.TAKES / n) for n in accuracy.ACTORS if accuracy.ACTORS[n] != accuracy.ACTORS[t]]
            if path not in takes:
                takes[path] = labelled_only(FillContext.from_take(load_take(path)))
            for case in range(args.cases):
                rng = np.random.default_rng([args.seed, ti, case, zlib.crc32(name.encode())])
                cut = cut_markers(takes[path], BODY_PARTS[part], seconds, rng)
                if cut is None:
                    continue
                for v, kw in table.items():
                    s = evaluate(cut, FillOptions(method="prior", prior=prior, self_prior=True, **kw))
                    results[v][name].append((s.rmse, s.filled, s.removed, accuracy.ACTORS[t]))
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
