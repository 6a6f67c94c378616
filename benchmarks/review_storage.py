"""Size of the review autosave (``TAKE.c3d.mocapfill/``) after a both-arms prior fill.

A prior fill keeps the k neighbour poses of every filled frame so the 3-D view can show what
the fill rests on. The gaps of a body part are solved together and share those poses; this
prints what the autosave folder holds after such a fill, as the GUI writes it (values
prewritten by the worker, then the session saved), on the demo and on a real take:

    .venv/bin/python benchmarks/review_storage.py [--real]

``--real``: also 01_01.c3d with both arms (14 markers) cut for 2 s, filled leave-one-actor-out
from the other actors' takes (reads those C3D files: a minute or more on a busy machine).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from mocapfill_gui.core.gaps import find_gaps  # noqa: E402
from mocapfill_gui.core.take import load_take  # noqa: E402
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill  # noqa: E402
from mocapfill_gui.engine.dispatch import fill_gaps  # noqa: E402
from mocapfill_gui.engine.evaluation import BODY_PARTS  # noqa: E402
from mocapfill_gui.review.session import History, SetCandidates  # noqa: E402
from mocapfill_gui.review.store import open_session  # noqa: E402

TAKES = REPO.parent / "shared" / "data" / "takes"


def folder_size(folder: Path) -> tuple[int, int]:
    files = [p for p in folder.iterdir() if p.is_file()]
    return sum(p.stat().st_size for p in files), len(files)


def fill_and_save(take_path: Path, markers: list[str], prior: list[str], k: int) -> dict:
    take = load_take(take_path)
    session, store, _, _ = open_session(take)
    try:
        wanted = {take.canonical.index(m) for m in markers}
        gaps = [g for g in session.gaps if g.marker in wanted]
        ctx = FillContext.from_take(take)
        t0 = time.perf_counter()
        outcomes = fill_gaps(ctx, gaps, FillOptions(method="prior", prior=prior, k=k))
        fill_s = time.perf_counter() - t0
        fills = [o for o in outcomes if isinstance(o, GapFill)]
        ids = {f.gap: store.prewrite(f) for f in fills}  # what the GUI's worker does
        History(session).push(SetCandidates(session, fills, ids=ids))
        size, n = folder_size(store.folder)
        return {
            "take": take_path.name,
            "gaps": len(gaps),
            "filled": len(fills),
            "k": k,
            "bytes": size,
            "files": n,
            "fill_s": fill_s,
            "take_bytes": take_path.stat().st_size,
        }
    finally:
        store.close()


def cut_both_arms(src: Path, out: Path, seconds: float = 2.0) -> Path:
    sys.path.insert(0, str(REPO / "tests"))
    from helpers import write_with_gaps

    take = load_take(src)
    n = int(seconds * take.rate)
    start = take.n_frames // 2
    cuts = [(take.canonical.index(lab), start, start + n) for lab in BODY_PARTS["both arms"]]
    return write_with_gaps(take, cuts, out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real", action="store_true", help="also a real take (01_01, both arms cut 2 s)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="mocapfill-storage-"))
    rows = []
    try:
        from mocapfill_gui.demo import make_demo
        from mocapfill_gui.demo.files import ARM_GAP

        demo = make_demo(tmp / "demo")
        rows.append(fill_and_save(demo.take, ARM_GAP[0], [str(p) for p in demo.prior], 32))
        if args.real:
            take = cut_both_arms(TAKES / "01_01.c3d", tmp / "01_01_both_arms.c3d")
            prior = [str(TAKES / n) for n in ("85_02.c3d", "HDM_mm_01-02_03_120.c3d")]
            assert find_gaps(load_take(take).positions).gaps
            rows.append(fill_and_save(take, list(BODY_PARTS["both arms"]), prior, 32))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(
        "\n| take | gaps filled | k | autosave folder | files | take file | fill (s) |\n|---|---|---|---|---|---|---|"
    )
    for r in rows:
        print(
            f"| {r['take']} | {r['filled']} of {r['gaps']} | {r['k']} | {r['bytes'] / 1e6:.1f} MB | {r['files']} "
            f"| {r['take_bytes'] / 1e6:.1f} MB | {r['fill_s']:.1f} |"
        )
    return 0 if all(np.isfinite(r["bytes"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
