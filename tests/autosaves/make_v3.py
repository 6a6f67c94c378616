"""Write ``tests/autosaves/v3/``: a review autosaved by mocapfill as it was released (format 3).

The fills are made as the GUI makes them (``fill_gaps``, the request stamped, one undoable
step per request, the autosave after each step) on 85_02.c3d with gaps cut into it
(``CUTS``; the cut take is made again by ``tests/test_autosave_compat.py`` from the shared
data, so the repository holds no take). Every kind of candidate the engine makes is in it:
auto's choices (a blend among them), the prior with its hold-out (the take's own frames) and neighbour poses, rigid,
pattern from a donor the technician chose, spline, linear; a refill's previous candidate (B),
accepted and rejected gaps, and the prior chosen for the take.

Run once, from the commit before outcomes were typed (this script needs that code)::

    .venv/bin/python -m tests.autosaves.make_v3
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests"))
OUT = REPO / "tests" / "autosaves" / "v3"
SHOWN = REPO / "tests" / "autosaves" / "v3-shown.json"  # what this release shows of the review it restores
TAKE = REPO.parent / "shared" / "data" / "takes" / "85_02.c3d"
# (label, start, stop): 0-based frames, stop exclusive
CUTS = (
    ("LWRA", 100, 160),
    ("LFHD", 300, 420),
    ("RKNE", 0, 40),
    ("RTOE", 500, 512),
    ("LKNE", 600, 630),
    ("RWRA", 700, 730),
    ("LELB", 200, 230),
    ("C7", 400, 415),
    ("LTOE", 400, 520),
    ("RELB", 250, 310),
    ("RFRM", 250, 310),
    ("RWRB", 250, 310),
    ("RFIN", 250, 310),
)
K = 4  # small neighbour sets keep the pose blocks small
PRIOR = tuple(str(REPO.parent / "shared" / "data" / "takes" / f) for f in ("01_01.c3d", "HDM_mm_01-02_03_120.c3d"))


def cut_take(folder: Path) -> Path:
    from helpers import write_with_gaps
    from mocapfill_gui.core.take import load_take

    take = load_take(TAKE)
    cuts = [(take.canonical.index(label), a, b) for label, a, b in CUTS]
    return write_with_gaps(take, cuts, folder / "85_02_cut.c3d")


def shown(take) -> dict:
    """What the technician is shown of the review in ``OUT``, restored by this code: per gap its
    state and, for A and B, the method, the panel's words and the settings "Load" puts back."""
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.review import provenance
    from mocapfill_gui.review.store import ReviewStore, new_session

    def candidate(c) -> dict:
        return {
            "method": c.method,
            "describe": provenance.describe(c),
            "compact": provenance.describe(c, compact=True),
            "short": provenance.short_text(c),
            "settings": asdict(provenance.settings_of(c)),
            "donors": list(c.donors),
            "quality": c.quality,
            "quality_basis": c.quality_basis,
            "group": c.group,
            "evidence": None if c.evidence is None else [c.evidence.method, c.evidence.note, len(c.evidence.tests)],
            "neighbours": c.neighbours is not None and c.neighbours.poses is not None,
        }

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "review"
        shutil.copytree(OUT, folder)
        session = new_session(take, take.sha256, find_gaps(take.positions).gaps)
        store = ReviewStore(folder, take.sha256)
        store.load_into(session, sweep=False)
        store.close()
        assert not store.problems, store.problems
    gaps = {}
    for g, e in session.entries.items():
        if e.candidate is None and e.decision is None:
            continue
        gaps[g.key] = {
            "state": str(e.state),
            "A": candidate(e.candidate) if e.candidate is not None else None,
            "B": candidate(e.previous) if e.previous is not None else None,
        }
    return {"sha256": take.sha256, "prior": session.prior_choice, "gaps": gaps}


def main() -> int:
    from mocapfill_gui.core.gaps import Gap
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
    from mocapfill_gui.engine.classic.fills import choose_pattern_donor
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.review import provenance
    from mocapfill_gui.review.session import ACCEPTED, REJECTED, Decide, History, SetCandidates
    from mocapfill_gui.review.store import open_session

    with tempfile.TemporaryDirectory() as tmp:
        path = cut_take(Path(tmp))
        take = load_take(path)
        ctx = FillContext.from_take(take)
        session, store, _, problem = open_session(take)
        assert not problem, problem
        h = History(session)
        gap = {label: Gap(take.canonical.index(label), a, b) for label, a, b in CUTS}

        def fill(labels: list[str], **asked) -> list[GapFill]:
            options = FillOptions(k=K, **asked)
            outs = fill_gaps(ctx, [gap[lab] for lab in labels], options)
            fills = [o for o in outs if isinstance(o, GapFill)]
            provenance.stamp(fills, provenance.request_settings(options))
            h.push(SetCandidates(session, fills))
            for o in outs:
                print(f"{asked.get('method', 'auto'):8s} {take.canonical[o.gap.marker]:5s} -> {o.method}")
            return fills

        fill(["RTOE"], method="linear")  # refilled by auto below: its B
        fill(["LWRA", "LFHD", "RKNE", "RTOE", "LTOE", "RELB", "RFRM", "RWRB", "RFIN"], method="auto", prior=PRIOR)
        fill(["LKNE"], method="prior", w_skeleton=5.0)
        fill(["RWRA"], method="rigid")
        fill(["LELB"], method="pattern", donors=(choose_pattern_donor(ctx, gap["LELB"]),))
        fill(["C7"], method="spline")
        h.push(Decide(session, [gap["LWRA"], gap["LKNE"]], ACCEPTED))
        h.push(Decide(session, [gap["C7"]], REJECTED))
        session.set_prior_choice(["/lab/priors/cmu_walks"], [("L_WRA", "LWRA")])
        folder = store.folder
        store.close()
        if OUT.exists():
            shutil.rmtree(OUT)
        shutil.copytree(folder, OUT, ignore=shutil.ignore_patterns("review.lock", ".*"))
        SHOWN.write_text(json.dumps(shown(take), indent=1) + "\n")
    size = sum(p.stat().st_size for p in OUT.iterdir())
    print(f"wrote {len(list(OUT.iterdir()))} files ({size / 1e3:.0f} kB) to {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
