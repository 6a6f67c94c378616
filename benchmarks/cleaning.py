"""Cleaning beyond gaps: faults injected into the shared takes, found by the check stage and fixed.

Each trial copies one of the four full-body takes and injects ``--faults`` faults of one kind, one
per equal slice of the take (different markers):

- swaps: two markers of the actor exchange their samples for 5-120 frames; 50-300 mm apart at the
  first swapped frame; alternately on one segment (their distance varies by less than 5 mm over
  the take) and across segments;
- spikes: 1-5 frames of one marker moved 20-200 mm (log-uniform) in a random direction;
- fragments: 0.1-4 s of one marker moved under a new unlabelled label (``*90``), with 0-3 frames at
  each end lost from both; in every other trial a decoy beside it: the marker of the same actor
  nearest to it copied under a second unlabelled label over the same frames.

A finding matches a fault when it is of the same kind, names the same markers and overlaps its
frames. Findings that the unmodified take also gives (the recordings' own faults) are left out
of precision and counted apart. Printed per kind: precision, recall (swaps from 10 frames and
spikes from 30 mm apart, the targets' ranges), false findings per minute on the unmodified
takes, the RMS error of the fixed stretches against the clean take (swaps and fragments: every
matched fault's fix applied, the involved markers over the fault's and the finding's frames),
and the check's time on a 60 s take (each shared take played forward and back until it lasts
60 s; best of three runs, the machine's load noted by the reader).

    .venv/bin/python benchmarks/cleaning.py [--trials 12] [--faults 4] [--seed 23] [--vendors]
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
TAKES = REPO.parent / "shared" / "data" / "takes"
SOURCES = ["01_01.c3d", "85_02.c3d", "85_12.c3d", "HDM_mm_01-02_03_120.c3d"]
VENDORS = REPO.parent / "shared" / "data" / "vendors"
# other marker sets, rates and systems, as a look at takes the method was not tuned on: the actor
# of Vicon.c3d (100 Hz, 43 upper-body markers, the box beside it left out) and Qualisys.c3d (200 Hz)
VENDOR_SOURCES = {"Vicon.c3d": "Daphnee", "Qualisys.c3d": ""}
KINDS = ("swap", "spike", "fragment")
ONE_SEGMENT_SD_MM = 5.0


@dataclass
class Fault:
    kind: str
    markers: tuple[int, ...]  # swap (a, b) sorted; spike (m,); fragment (fragment column, m)
    start: int
    stop: int
    size: float  # swap: frames; spike: mm; fragment: frames
    detail: str = ""  # swap: "one segment" / "across"


def load_contexts(vendors: bool = False):
    """(name, context, markers faults are injected into): the shared takes' CMU markers, and with
    ``vendors`` the actors of VENDOR_SOURCES (their markers seen in 95 % of the frames)."""
    from mocapfill_gui.core.skeleton import CMU_MARKERS
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.engine.api import FillContext

    out = []
    for name in SOURCES:
        take = load_take(TAKES / name)
        ctx = FillContext.from_take(take)
        members = [i for i, c in enumerate(ctx.labels) if c in CMU_MARKERS and ctx.subject_of(i)]
        out.append((take.name, ctx, members))
    for name, subject in VENDOR_SOURCES.items() if vendors else ():
        take = load_take(VENDORS / name)
        ctx = FillContext.from_take(take)
        seen = np.isfinite(ctx.positions).all(axis=2).mean(axis=0)
        members = [i for i in range(ctx.n_markers) if ctx.subject_of(i) == subject and seen[i] >= 0.95]
        out.append((take.name, ctx, members))
    return out


def _slots(n: int, count: int, margin: int) -> list[tuple[int, int]]:
    edges = np.linspace(margin, n - margin, count + 1).astype(int)
    return [(int(a), int(b)) for a, b in itertools.pairwise(edges)]


def _margin(ctx) -> int:
    """Frames kept free of faults at each end of the take: a second, or a tenth of a short take."""
    return min(int(ctx.rate), ctx.n_frames // 10)


def _seen(pos: np.ndarray, markers, lo: int, hi: int) -> bool:
    return bool(np.isfinite(pos[max(0, lo) : hi, list(markers)]).all())


def inject_swaps(ctx, members, rng, count):
    pos = ctx.positions.copy()
    faults, used = [], set()
    d_all = np.linalg.norm(pos[:, members, None] - pos[:, None, members], axis=3)
    sd = np.nanstd(d_all, axis=0)
    for k, (lo, hi) in enumerate(_slots(ctx.n_frames, count, _margin(ctx))):
        one_segment = k % 2 == 0
        for _ in range(2000):
            length = int(rng.integers(5, 121))
            if hi - lo - length - 4 <= 0:
                continue
            start = int(rng.integers(lo + 2, hi - length - 2))
            ia, ib = rng.choice(len(members), 2, replace=False)
            a, b = members[ia], members[ib]
            if {a, b} & used or (sd[ia, ib] < ONE_SEGMENT_SD_MM) != one_segment:
                continue
            d = float(np.linalg.norm(pos[start, a] - pos[start, b]))
            if not (50 <= d <= 300) or not _seen(pos, (a, b), start - 2, start + length + 2):
                continue
            pos[start : start + length, [a, b]] = pos[start : start + length, [b, a]]
            used |= {a, b}
            detail = "one segment" if one_segment else "across"
            faults.append(Fault("swap", (min(a, b), max(a, b)), start, start + length, length, detail))
            break
    return replace(ctx, positions=pos), faults


def inject_spikes(ctx, members, rng, count):
    pos = ctx.positions.copy()
    faults, used = [], set()
    for lo, hi in _slots(ctx.n_frames, count, _margin(ctx)):
        for _ in range(2000):
            length = int(rng.integers(1, 6))
            start = int(rng.integers(lo + 3, hi - length - 3))
            m = members[int(rng.integers(len(members)))]
            if m in used or not _seen(pos, (m,), start - 3, start + length + 3):
                continue
            size = float(np.exp(rng.uniform(np.log(20), np.log(200))))
            v = rng.normal(size=3)
            pos[start : start + length, m] += size * v / np.linalg.norm(v)
            used.add(m)
            faults.append(Fault("spike", (m,), start, start + length, size))
            break
    return replace(ctx, positions=pos), faults


def inject_fragments(ctx, members, rng, count, decoys: bool):
    n, m_n = ctx.positions.shape[:2]
    extra = count * (2 if decoys else 1)
    pos = np.concatenate([ctx.positions, np.full((n, extra, 3), np.nan)], axis=1)
    labels = list(ctx.labels) + [f"*{90 + i}" for i in range(extra)]
    subjects = tuple(ctx.subjects or [""] * m_n) + ("",) * extra
    names = tuple(ctx.names or ctx.labels) + tuple(labels[m_n:])
    faults, used, col = [], set(), m_n
    for lo, hi in _slots(n, count, _margin(ctx)):
        for _ in range(2000):
            length = int(rng.uniform(0.1, 4.0) * ctx.rate)
            lost_a, lost_b = int(rng.integers(0, 4)), int(rng.integers(0, 4))
            if hi - lo - length - lost_a - lost_b - 6 <= 0:
                continue
            start = int(rng.integers(lo + 3 + lost_a, hi - length - lost_b - 3))
            m = members[int(rng.integers(len(members)))]
            if m in used or not _seen(pos, (m,), start - lost_a - 3, start + length + lost_b + 3):
                continue
            pos[start : start + length, col] = pos[start : start + length, m]
            pos[start - lost_a : start + length + lost_b, m] = np.nan
            faults.append(Fault("fragment", (col, m), start, start + length, length))
            used.add(m)
            col += 1
            if decoys:  # the hardest ghost: the marker nearest to m where the fragment starts
                others = [o for o in members if o != m and _seen(pos, (o,), start, start + length)]
                d = [np.linalg.norm(pos[start, o] - pos[start, col]) for o in others]
                o = others[int(np.argmin(d))]
                pos[start : start + length, col] = pos[start : start + length, o]
                col += 1
            break
    keep = list(range(col))
    ctx = replace(
        ctx,
        positions=pos[:, keep],
        labels=labels[:col],
        subjects=subjects[:col],
        names=names[:col],
    )
    return ctx, faults


def _same(f, kind: str, markers, start: int, stop: int) -> bool:
    return str(f.kind) == kind and tuple(f.markers) == tuple(markers) and f.start < stop and start < f.stop


def fixed_error(clean: np.ndarray, faulty: np.ndarray, finding, fault: Fault) -> np.ndarray:
    """Squared errors of the involved markers over the fault's and the finding's frames, the fix applied."""
    from mocapfill_gui.core.edits import apply_edits

    n, m = faulty.shape[:2]
    res, cam = np.zeros((n, m), np.float32), np.zeros((n, m), np.uint8)
    fixed, _, _ = apply_edits(faulty, res, cam, [finding.edit])
    lo, hi = min(fault.start, finding.start), max(fault.stop, finding.stop)
    markers = list(fault.markers) if fault.kind == "swap" else [fault.markers[1]]
    truth, got = clean[lo:hi, markers], fixed[lo:hi, markers]
    both = np.isfinite(truth).all(axis=2)
    lost = both & ~np.isfinite(got).all(axis=2)  # a clean sample the fix left missing: counted as its marker's
    err = np.where(both[..., None], np.nan_to_num(got) - np.nan_to_num(truth), 0.0)
    err[lost] = 0.0
    return (err**2).sum(axis=2)[both & ~lost]


def run(args) -> None:
    from mocapfill_gui.engine.check import check_take

    rng = np.random.default_rng(args.seed)
    contexts = load_contexts(args.vendors)
    background, times, minutes = {}, [], 0.0
    for name, ctx, _ in contexts:
        t0 = time.perf_counter()
        found = check_take(ctx)
        seconds = time.perf_counter() - t0
        times.append((name, seconds, ctx.n_frames / ctx.rate))
        background[name] = found
        minutes += ctx.n_frames / ctx.rate / 60
        for f in found:
            print(f"  unmodified {name}: {f.kind} {[ctx.name_of(m) for m in f.markers]} "
                  f"{ctx.frames_text(f.start, f.stop)} conf {f.confidence:.2f}: {f.basis}")  # fmt: skip
    stats = {
        k: {"found": 0, "matched": 0, "truth": [], "hit": [], "sq": [], "exact": 0, "missed": [], "left": 0, "over": 0}
        for k in KINDS
    }
    for trial in range(args.trials):
        for kind in KINDS:
            name, ctx, members = contexts[trial % len(contexts)]
            if kind == "swap":
                faulty, faults = inject_swaps(ctx, members, rng, args.faults)
            elif kind == "spike":
                faulty, faults = inject_spikes(ctx, members, rng, args.faults)
            else:
                faulty, faults = inject_fragments(ctx, members, rng, args.faults, decoys=trial % 2 == 1)
            found = [f for f in check_take(faulty) if str(f.kind) == kind]
            fresh = [f for f in found if not any(_same(b, kind, f.markers, f.start, f.stop) for b in background[name])]
            s = stats[kind]
            s["found"] += len(fresh)
            for fault in faults:
                hit = [f for f in fresh if _same(f, kind, fault.markers, fault.start, fault.stop)]
                s["truth"].append(fault)
                s["hit"].append(bool(hit))
                if hit:
                    s["matched"] += 1
                    f = hit[0]
                    s["exact"] += int(f.start == fault.start and f.stop == fault.stop)
                    s["left"] += max(0, f.start - fault.start) + max(0, fault.stop - f.stop)  # faulty frames not fixed
                    s["over"] += max(0, fault.start - f.start) + max(0, f.stop - fault.stop)  # good frames fixed
                    if kind != "spike":
                        s["sq"].append(fixed_error(ctx.positions if kind == "swap" else _clean_of(ctx, faulty),
                                                   faulty.positions, f, fault))  # fmt: skip
                else:
                    s["missed"].append((name, fault))
            for f in fresh:
                if not any(_same(f, kind, t.markers, t.start, t.stop) for t in faults):
                    print(f"  extra {name} {kind}: {[faulty.name_of(m) for m in f.markers]} "
                          f"{faulty.frames_text(f.start, f.stop)} conf {f.confidence:.2f}: {f.basis}")  # fmt: skip
    _table(stats, background, minutes, times, time_60s(contexts))


def sixty_seconds(ctx):
    """``ctx`` played forward, then backward, and so on, cut to 60 s: a take of that length with the
    same markers and motion (the turns are smooth: the marker retraces its path)."""
    n = int(round(60 * ctx.rate))
    reps = []
    while sum(len(r) for r in reps) < n:
        reps.append(ctx.positions if len(reps) % 2 == 0 else ctx.positions[::-1])
    return replace(ctx, positions=np.concatenate(reps)[:n])


def time_60s(contexts, runs: int = 3) -> list[tuple[str, float]]:
    from mocapfill_gui.engine.check import check_take

    out = []
    for name, ctx, _ in contexts:
        long = sixty_seconds(ctx)
        best = float("inf")
        for _ in range(runs):
            t0 = time.perf_counter()
            check_take(long)
            best = min(best, time.perf_counter() - t0)
        out.append((name, best))
    return out


def _clean_of(ctx, faulty):
    """The clean take's positions in the columns of a take with fragments appended."""
    extra = faulty.n_markers - ctx.n_markers
    return np.concatenate([ctx.positions, np.full((ctx.n_frames, extra, 3), np.nan)], axis=1)


def _table(stats, background, minutes, times, sixty) -> None:
    false_n = sum(len(v) for v in background.values())
    per_min = false_n / minutes
    print()
    print(f"findings on the unmodified takes: {false_n} in {minutes:.2f} min = {per_min:.2f} per minute")
    print("check time on the takes as they are: " + ", ".join(f"{n} ({d:.1f} s) {s:.2f} s" for n, s, d in times))
    print("check time on a 60 s take: " + ", ".join(f"{n} {s:.2f} s" for n, s in sixty)
          + f" (worst {max(s for _, s in sixty):.2f} s)")  # fmt: skip
    print()
    print("| kind | faults | precision | recall (all) | recall (target range) | fixed RMS mm | exact frames |")
    print("|---|---|---|---|---|---|---|")
    for kind, s in stats.items():
        truth, hit = s["truth"], np.array(s["hit"], bool)
        if kind == "swap":
            target = np.array([t.size >= 10 for t in truth])
        elif kind == "spike":
            target = np.array([t.size >= 30 for t in truth])
        else:
            target = np.ones(len(truth), bool)
        prec = s["matched"] / s["found"] if s["found"] else float("nan")
        rec_all = hit.mean() if hit.size else float("nan")
        rec_t = hit[target].mean() if target.any() else float("nan")
        sq = np.concatenate(s["sq"]) if s["sq"] else np.zeros(0)
        rms = f"{np.sqrt(sq.mean()):.2f}" if sq.size else "-"
        exact = f"{s['exact']}/{s['matched']}" + (f" ({s['left']} faulty frames kept, {s['over']} good cut)"
                                                  if kind == "spike" and s["exact"] < s["matched"] else "")  # fmt: skip
        print(f"| {kind} | {len(truth)} | {prec:.3f} | {rec_all:.3f} | {rec_t:.3f} | {rms} | {exact} |")
    for kind, s in stats.items():
        for name, t in s["missed"]:
            where = f"markers {t.markers} frames {t.start}..{t.stop}"
            print(f"  missed {kind} in {name}: {where} size {t.size:.0f} {t.detail}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=12, help="trials per kind (takes in turn)")
    p.add_argument("--faults", type=int, default=4, help="faults per trial")
    p.add_argument("--seed", type=int, default=23)
    p.add_argument("--vendors", action="store_true", help="also Vicon.c3d's actor and Qualisys.c3d (other sets)")
    run(p.parse_args())


if __name__ == "__main__":
    main()
