"""The demo as real C3D files in a cache folder: one take with gaps, and a small prior.

The take waves both arms while walking and loses both forearms for 1.5 s in the middle of
the wave, plus a few short everyday gaps; the prior is other walks and waves of the same
figure. Files are written once per recipe version and reused, so ``--demo`` starts fast.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mocapfill_gui.core.files import create_temp
from mocapfill_gui.core.paths import cache_dir
from mocapfill_gui.demo.figure import LABELS, Motion, animate

RECIPE = "demo-v2"  # bump when the generated data changes
SUBJECT = "Demo"

TAKE = Motion(seconds=10.0, wave_start=3.0, wave_stop=7.5, wave_arms="both", seed=0)
PRIOR = [
    Motion(seconds=8.0, speed=1000, cadence=0.85, wave_start=2.0, wave_stop=6.0, wave_arms="both", seed=3),
    Motion(seconds=8.0, speed=1250, cadence=0.95, wave_start=1.5, wave_stop=5.5, wave_arms="right", seed=5),
    Motion(seconds=8.0, speed=1150, cadence=0.9, wave_start=3.0, wave_stop=7.0, wave_arms="left", seed=7, scale=1.02),
    Motion(seconds=8.0, speed=900, cadence=0.8, wave_start=1.0, wave_stop=7.0, wave_arms="both", seed=9, scale=0.98),
]
ARM_GAP = (["LELB", "LFRM", "LWRA", "LWRB", "LFIN", "RELB", "RFRM", "RWRA", "RWRB", "RFIN"], 4.2, 5.7)
SHORT_GAPS = [("LKNE", 1.2, 1.35), ("RTOE", 2.0, 2.25), ("LFHD", 8.0, 8.12), ("RSHN", 8.6, 8.9), ("STRN", 0.5, 0.6)]


@dataclass
class DemoFiles:
    take: Path
    prior: list[Path]
    folder: Path


def demo_cache_dir() -> Path:
    return cache_dir() / RECIPE


def cut_gaps(pos: np.ndarray, rate: float, gaps) -> np.ndarray:
    out = pos.copy()
    for labels, a, b in gaps:
        for lab in [labels] if isinstance(labels, str) else labels:
            out[int(round(a * rate)) : int(round(b * rate)), LABELS.index(lab)] = np.nan
    return out


def write_c3d(path: Path, positions: np.ndarray, rate: float, labels: list[str]) -> None:
    """Write a points-only C3D with ezc3d, atomically (another process may read the cache)."""
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = [f"{SUBJECT}:{lab}" for lab in labels]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    F, M, _ = positions.shape
    pts = np.ones((4, M, F))
    pts[:3] = np.transpose(positions, (2, 1, 0))
    pts[:, np.isnan(pts[:3]).any(axis=0)] = np.nan
    c["data"]["points"] = pts
    fd, tmp = create_temp(path, suffix=".c3d")
    os.close(fd)
    try:
        c.write(str(tmp))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def make_demo(folder: str | Path | None = None, force: bool = False) -> DemoFiles:
    """Create (or reuse) the demo files; returns their paths."""
    folder = Path(folder) if folder else demo_cache_dir()
    prior_dir = folder / "prior"
    prior_dir.mkdir(parents=True, exist_ok=True)
    take = folder / "demo_walk_wave.c3d"
    prior = [prior_dir / f"demo_prior_{i + 1:02d}.c3d" for i in range(len(PRIOR))]
    if force or not take.exists():
        pos = animate(TAKE)
        write_c3d(take, cut_gaps(pos, TAKE.rate, [ARM_GAP, *SHORT_GAPS]), TAKE.rate, LABELS)
    for p, m in zip(prior, PRIOR):
        if force or not p.exists():
            write_c3d(p, animate(m), m.rate, LABELS)
    return DemoFiles(take, prior, folder)


def ground_truth() -> np.ndarray:
    """The demo take before its gaps were cut, for checking fills."""
    return animate(TAKE)


__all__ = ["DemoFiles", "cut_gaps", "demo_cache_dir", "ground_truth", "make_demo", "write_c3d"]
