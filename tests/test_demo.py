"""The built-in demo: real C3D files of a procedurally animated CMU-marker figure."""

from __future__ import annotations

import time

import numpy as np

from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.skeleton import CMU_MARKERS, cmu_sticks, sticks_for
from mocapfill_gui.core.take import load_take
from mocapfill_gui.demo import make_demo
from mocapfill_gui.demo.figure import LABELS
from mocapfill_gui.demo.files import ARM_GAP, TAKE, ground_truth
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from timings import record


def test_demo_files_are_readable_takes_with_the_designed_gaps(tmp_path):
    t0 = time.perf_counter()
    files = make_demo(tmp_path)
    record("demo_files", make_s=time.perf_counter() - t0)
    take = load_take(files.take)
    assert take.rate == TAKE.rate and take.units == "mm" and sorted(take.canonical) == CMU_MARKERS
    assert take.labels[0].startswith("Demo:")
    gaps = find_gaps(take.positions).gaps
    labels, a, b = ARM_GAP
    arm = [g for g in gaps if take.canonical[g.marker] in labels]
    assert len(arm) == len(labels) and all((g.start, g.stop) == (round(a * 120), round(b * 120)) for g in arm)
    truth = ground_truth()
    seen = np.isfinite(take.positions)
    assert np.abs(take.positions[seen] - truth[seen]).max() < 1e-2  # float32 storage
    for p in files.prior:
        prior = load_take(p)
        assert prior.canonical == take.canonical and not find_gaps(prior.positions).gaps
    # second call reuses the files
    stamp = files.take.stat().st_mtime_ns
    assert make_demo(tmp_path).take.stat().st_mtime_ns == stamp


def test_demo_figure_keeps_its_rigid_segments_rigid():
    pos = ground_truth()
    idx = {lab: i for i, lab in enumerate(LABELS)}
    for cluster in (
        ["LFHD", "RFHD", "LBHD", "RBHD"],
        ["LFWT", "RFWT", "LBWT", "RBWT"],
        ["LFRM", "LWRA", "LWRB", "LFIN"],
    ):
        for i, a in enumerate(cluster):
            for b in cluster[i + 1 :]:
                d = np.linalg.norm(pos[:, idx[a]] - pos[:, idx[b]], axis=1)
                assert d.std() < 2.0, (a, b, d.std())
    # and the figure moves: walks forward several metres and raises the hands in the wave
    pelvis = pos[:, idx["LFWT"]]
    assert np.linalg.norm(pelvis[-1, :2] - pelvis[0, :2]) > 5000
    wave = slice(int(TAKE.wave_start * 120) + 120, int(TAKE.wave_stop * 120) - 120)
    assert (pos[wave, idx["RFIN"], 2] > pos[wave, idx["RFHD"], 2]).mean() > 0.8
    assert len(cmu_sticks(LABELS)) == len(sticks_for(LABELS, pos)) >= 50


def test_demo_prior_fills_the_arm_gap_far_better_than_a_straight_line(tmp_path):
    files = make_demo(tmp_path)
    take = load_take(files.take)
    ctx = FillContext.from_take(take)
    arm = [g for g in find_gaps(take.positions).gaps if take.canonical[g.marker] in ARM_GAP[0]]
    truth = ground_truth()
    errors = {}
    for method, prior in (("prior", [str(p) for p in files.prior]), ("linear", None)):
        outs = fill_gaps(ctx, arm, FillOptions(method=method, prior=prior))
        assert all(isinstance(o, GapFill) for o in outs), outs
        errors[method] = float(
            np.mean(
                [
                    np.sqrt(((o.values - truth[o.gap.start : o.gap.stop, o.gap.marker]) ** 2).sum(axis=1).mean())
                    for o in outs
                ]
            )
        )
    # measured: prior 5 mm, linear 98 mm (the wave keeps time with the steps, so the visible
    # legs tell the prior where the hidden forearms are)
    assert errors["prior"] < 0.2 * errors["linear"], errors
