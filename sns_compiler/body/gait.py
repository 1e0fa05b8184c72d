"""Gait measures of a closed-loop recording: stance bars, stepping frequency, duty factor,
inter-leg phase, speed, body attitude (the quantities of the SimRoach2 paper's Figs. 10-15).

A leg is in stance while its foot is stuck (the recording's ``stuck`` array, one column per foot).
Every function takes plain arrays: times in s, positions in cm, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

TRIPODS = (("L1", "R2", "L3"), ("R1", "L2", "R3"))


def stance_intervals(t: np.ndarray, stuck: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) of every complete stance of one foot (a run of True between two False)."""
    s = np.asarray(stuck, dtype=bool)
    d = np.diff(s.astype(np.int8))
    on = np.flatnonzero(d == 1) + 1
    off = np.flatnonzero(d == -1) + 1
    out = []
    for a in on:
        later = off[off > a]
        if len(later):
            out.append((float(t[a]), float(t[later[0]])))
    return out


def onsets(t: np.ndarray, stuck: np.ndarray) -> np.ndarray:
    """Times at which a foot becomes stuck (touch-down)."""
    s = np.asarray(stuck, dtype=bool)
    return t[np.flatnonzero(np.diff(s.astype(np.int8)) == 1) + 1]


def relative_phase(ref: np.ndarray, other: np.ndarray) -> float:
    """Circular mean phase (0..1) of ``other``'s onsets within ``ref``'s cycles (NaN if none)."""
    ph = []
    for a, b in zip(ref[:-1], ref[1:], strict=False):
        inside = other[(other >= a) & (other < b)]
        ph += [(x - a) / (b - a) for x in inside]
    if not ph:
        return math.nan
    z = np.mean(np.exp(2j * math.pi * np.array(ph)))
    return float(np.angle(z) / (2 * math.pi)) % 1.0


def phase_distance(p: float, target: float) -> float:
    """Circular distance (0..0.5) between two phases in cycles."""
    d = abs((p - target) % 1.0)
    return min(d, 1.0 - d)


@dataclass
class GaitSummary:
    """Gait measures over one window of a closed-loop run (see :func:`summarize`).

    Forward is the body's heading at the start of the window. ``frequency`` (Hz), ``duty``
    (fraction of the window in stance) and ``phase`` (cycles, of the leg's touch-downs within
    L1's step cycles; NaN when there are too few) are per leg; ``roll`` and ``pitch`` are the
    (min, max) attitude over the window (deg).
    """

    speed: float  # cm/s, forward (body x at the start of the window)
    lateral_drift: float  # cm, sideways over the window
    distance: float  # cm, forward over the window
    frequency: dict[str, float] = field(default_factory=dict)  # Hz, stance onsets per second
    duty: dict[str, float] = field(default_factory=dict)  # fraction of the window in stance
    phase: dict[str, float] = field(default_factory=dict)  # onset phase relative to L1
    roll: tuple[float, float] = (math.nan, math.nan)  # deg
    pitch: tuple[float, float] = (math.nan, math.nan)  # deg
    steps: int = 0  # stance onsets of all legs in the window

    @property
    def tripod_error(self) -> float:
        """Largest distance (cycles) of a leg's phase from its tripod's ideal (0 or 0.5)."""
        want = {leg: 0.0 for leg in TRIPODS[0]} | {leg: 0.5 for leg in TRIPODS[1]}
        errs = [phase_distance(self.phase[k], v) for k, v in want.items() if k in self.phase]
        return max(errs) if errs and not any(math.isnan(e) for e in errs) else math.nan


def summarize(
    data: dict[str, np.ndarray], feet: list[str], t0: float = 1.0, t1: float | None = None
) -> GaitSummary:
    """Gait measures over the window [t0, t1] (s) of a closed-loop recording.

    ``data`` holds ``t`` (s), ``base_pos`` (cm, one row per sample), ``base_orn`` (quaternions
    x, y, z, w) and ``stuck`` (one column per foot, in the order of ``feet``); ``t1`` defaults to
    the last sample. Phases are relative to L1's touch-downs. Raises ValueError if the window
    holds fewer than two samples.
    """
    t = np.asarray(data["t"], dtype=float)
    t1 = float(t[-1]) if t1 is None else t1
    w = (t >= t0) & (t <= t1)
    if w.sum() < 2:
        raise ValueError(f"the window {t0}..{t1} s holds fewer than two samples")
    pos = np.asarray(data["base_pos"])[w]
    orn = np.asarray(data["base_orn"])[w]
    roll, pitch = euler_roll_pitch(orn)
    # forward = the body's initial heading in the window
    yaw0 = heading(orn[0])
    fwd = np.array([math.cos(yaw0), math.sin(yaw0)])
    d = pos[-1, :2] - pos[0, :2]
    dist = float(d @ fwd)
    lat = float(d @ np.array([-fwd[1], fwd[0]]))
    span = float(t[w][-1] - t[w][0])
    stuck = np.asarray(data["stuck"])[w]
    tw = t[w]
    ons = {f: onsets(tw, stuck[:, i]) for i, f in enumerate(feet)}
    freq = {f: (len(o) - 1) / (o[-1] - o[0]) if len(o) > 1 else 0.0 for f, o in ons.items()}
    duty = {f: float(stuck[:, i].mean()) for i, f in enumerate(feet)}
    ref = ons.get("L1", np.zeros(0))
    phase = {f: relative_phase(ref, o) for f, o in ons.items()}
    return GaitSummary(
        speed=dist / span if span > 0 else math.nan,
        lateral_drift=lat,
        distance=dist,
        frequency=freq,
        duty=duty,
        phase=phase,
        roll=(float(np.degrees(roll.min())), float(np.degrees(roll.max()))),
        pitch=(float(np.degrees(pitch.min())), float(np.degrees(pitch.max()))),
        steps=int(sum(len(o) for o in ons.values())),
    )


def euler_roll_pitch(orn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) of quaternions (x, y, z, w), body-fixed x-y-z (PyBullet's)."""
    x, y, z, w = (np.asarray(orn)[:, i] for i in range(4))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def heading(q: np.ndarray) -> float:
    """Yaw (rad) of one quaternion (x, y, z, w)."""
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def joint_extremes(t: np.ndarray, q: np.ndarray, stuck: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per stance of one leg, the joint angle at touch-down (AEP) and at lift-off (PEP)."""
    aep, pep = [], []
    for a, b in stance_intervals(t, stuck):
        ia, ib = np.searchsorted(t, a), min(np.searchsorted(t, b), len(t) - 1)
        aep.append(q[ia])
        pep.append(q[ib])
    return np.array(aep), np.array(pep)
