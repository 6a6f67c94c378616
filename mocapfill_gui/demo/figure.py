"""A procedurally animated figure carrying the CMU 41-marker set, walking and waving.

Forward kinematics on a simple body: pelvis travelling along a gently curving path, legs and
arms swinging in the walking plane, and a wave that raises one or both arms and swings the
forearms sideways. Segment markers are fixed offsets in their segment's frame, so the rigid
clusters (head, pelvis, forearm + wrist + finger) stay rigid as on a real actor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapfill_gui.core.skeleton import CMU_MARKERS

LABELS = [
    "LFHD",
    "RFHD",
    "LBHD",
    "RBHD",
    "C7",
    "T10",
    "CLAV",
    "STRN",
    "RBAC",
    "LSHO",
    "LUPA",
    "LELB",
    "LFRM",
    "LWRA",
    "LWRB",
    "LFIN",
    "RSHO",
    "RUPA",
    "RELB",
    "RFRM",
    "RWRA",
    "RWRB",
    "RFIN",
    "LFWT",
    "RFWT",
    "LBWT",
    "RBWT",
    "LTHI",
    "LKNE",
    "LSHN",
    "LANK",
    "LHEE",
    "LTOE",
    "LMT5",
    "RTHI",
    "RKNE",
    "RSHN",
    "RANK",
    "RHEE",
    "RTOE",
    "RMT5",
]
assert sorted(LABELS) == CMU_MARKERS


@dataclass(frozen=True)
class Motion:
    """What the figure does; variations of these make the demo prior."""

    seconds: float = 10.0
    rate: float = 120.0
    speed: float = 1100.0  # mm/s along the path
    cadence: float = 0.9  # gait cycles per second
    turn: float = 0.25  # amplitude of heading changes, rad
    wave_start: float = 3.5  # s
    wave_stop: float = 7.0
    wave_arms: str = "both"  # "left", "right", "both", "none"
    wave_ratio: float = 2.0  # forearm swings per gait cycle: the wave keeps time with the steps
    scale: float = 1.0  # body size
    noise: float = 0.4  # mm of marker jitter
    seed: int = 0


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _smoothstep(t: np.ndarray, a: float, b: float, ramp: float = 0.6) -> np.ndarray:
    up = np.clip((t - a) / ramp, 0, 1)
    down = np.clip((b - t) / ramp, 0, 1)
    x = np.minimum(up, down)
    return x * x * (3 - 2 * x)


def animate(m: Motion) -> np.ndarray:
    """(frames, 41, 3) marker positions in mm, z up, in ``LABELS`` order."""
    n = int(round(m.seconds * m.rate))
    t = np.arange(n) / m.rate
    s = m.scale
    heading = m.turn * np.sin(2 * np.pi * t / 7.0 + m.seed)
    step = m.speed / m.rate
    root = np.zeros((n, 3))
    root[:, 0] = np.cumsum(step * np.cos(heading))
    root[:, 1] = np.cumsum(step * np.sin(heading))
    root -= root[n // 2] * np.array([1, 1, 0])
    f = np.stack([np.cos(heading), np.sin(heading), np.zeros(n)], axis=1)
    left = np.stack([-np.sin(heading), np.cos(heading), np.zeros(n)], axis=1)
    up = np.tile([0.0, 0.0, 1.0], (n, 1))
    phase = 2 * np.pi * m.cadence * t
    pelvis = root + up * (930 * s + 18 * s * np.cos(2 * phase))[:, None]

    def at(base, df=0.0, dl=0.0, du=0.0):
        return base + f * df * s + left * dl * s + up * du * s

    out: dict[str, np.ndarray] = {}
    # head and trunk
    neck = at(pelvis, du=520) + f * (25 * s * np.sin(2 * phase))[:, None] * 0.2
    head = at(neck, du=130)
    for side, sg in (("L", 1), ("R", -1)):
        out[side + "FHD"] = at(head, 85, 65 * sg, 35)
        out[side + "BHD"] = at(head, -85, 60 * sg, 25)
    out["C7"] = at(neck, -65, 0, 0)
    out["T10"] = at(pelvis, -105, 0, 300)
    out["CLAV"] = at(neck, 70, 0, -55)
    out["STRN"] = at(pelvis, 115, 0, 290)
    out["RBAC"] = at(pelvis, -110, -85, 380)
    for side, sg in (("L", 1), ("R", -1)):
        out[side + "FWT"] = at(pelvis, 115, 125 * sg, 45)
        out[side + "BWT"] = at(pelvis, -115, 75 * sg, 60)
    # legs
    for side, sg, ph in (("L", 1, 0.0), ("R", -1, np.pi)):
        hip = at(pelvis, 0, 90 * sg, -60)
        swing = 0.42 * np.sin(phase + ph)
        knee_flex = 0.55 * np.clip(np.sin(phase + ph + 1.3), 0, None) + 0.08
        d1 = _unit(f * np.sin(swing)[:, None] - up * np.cos(swing)[:, None])
        knee = hip + d1 * 420 * s
        a2 = swing - knee_flex
        d2 = _unit(f * np.sin(a2)[:, None] - up * np.cos(a2)[:, None])
        ankle = knee + d2 * 410 * s
        out[side + "THI"] = (hip + knee) / 2 + left * 75 * sg * s
        out[side + "KNE"] = knee + left * 55 * sg * s
        out[side + "SHN"] = knee + d2 * 200 * s + left * 50 * sg * s + f * 25 * s
        out[side + "ANK"] = ankle + left * 40 * sg * s
        out[side + "HEE"] = ankle - f * 65 * s - up * 40 * s
        out[side + "TOE"] = ankle + f * 150 * s - up * 60 * s
        out[side + "MT5"] = ankle + f * 105 * s - up * 55 * s + left * 45 * sg * s
    # arms
    for side, sg, ph in (("L", 1, np.pi), ("R", -1, 0.0)):
        shoulder = at(neck, -10, 175 * sg, -40)
        waving = m.wave_arms in ("both", "left" if sg > 0 else "right")
        b = _smoothstep(t, m.wave_start, m.wave_stop)[:, None] if waving else np.zeros((n, 1))
        sw = 0.35 * np.sin(phase + ph)
        upper_walk = f * np.sin(sw)[:, None] - up * np.cos(sw)[:, None]
        upper_wave = left * (0.75 * sg) + up * 0.55 + f * 0.25
        u1 = _unit((1 - b) * upper_walk + b * upper_wave)
        elbow = shoulder + u1 * 290 * s
        fw = 0.6 * np.sin(m.wave_ratio * phase)
        fore_walk = f * np.sin(sw + 0.35)[:, None] - up * np.cos(sw + 0.35)[:, None]
        fore_wave = up + left * (sg * fw)[:, None] + f * 0.15
        u2 = _unit((1 - b) * fore_walk + b * fore_wave)
        wrist = elbow + u2 * 265 * s
        across = _unit(np.cross(u2, left * sg))
        out[side + "SHO"] = shoulder + up * 35 * s
        out[side + "UPA"] = (shoulder + elbow) / 2 + _unit(np.cross(u1, f)) * 45 * sg * s
        out[side + "ELB"] = elbow + across * 35 * s
        out[side + "FRM"] = elbow + u2 * 130 * s + across * 40 * s
        out[side + "WRA"] = wrist + across * 28 * s
        out[side + "WRB"] = wrist - across * 28 * s
        out[side + "FIN"] = wrist + u2 * 85 * s + across * 10 * s
    pos = np.stack([out[k] for k in LABELS], axis=1)
    rng = np.random.default_rng(m.seed + 1)
    return pos + rng.normal(0, m.noise, pos.shape)
