"""AnimatLab current stimuli as time courses, and their expression as the project's stimuli.

AnimatLab's current stimulus is a small state machine stepped once per simulation time slice
(AnimatSim ``CurrentStimulus``): it is active from slice round(StartTime/dt) to round(EndTime/dt)
inclusive (always, with AlwaysActive); while active it gives CurrentOn for CycleOnDuration, then
CurrentOff for CycleOffDuration, repeating for BurstOnDuration, then CurrentBurstOff for
BurstOffDuration, and so on; a Tonic stimulus with an equation re-evaluates it every slice, at
t = slice·dt − StartTime (s), in nA. The importer runs that machine for the whole run, then looks
for project stimuli (constant, pulse, ramp) that give the same current at every neural step, and
checks them with the project's own stimulus evaluation: a stimulus is mapped only if the two
agree at every step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...stimuli import evaluate_stimulus
from .equation import EquationError, linear
from .model import Stimulus

#: at most this many constant segments are written as separate stimuli
MAX_SEGMENTS = 64


def slices(x_s: float, slice_s: float) -> int:
    """AnimatLab's conversion of a time (s) to time slices: (long)(x/dt + 0.5)."""
    return int(x_s / slice_s + 0.5)


def series(st: Stimulus, slice_s: float, n_slices: int) -> np.ndarray:
    """Current (nA) injected by ``st`` in each of ``n_slices`` time slices of ``slice_s`` s."""
    s0, s1 = slices(st.start_s, slice_s), slices(st.end_s, slice_s)
    con, coff = slices(st.cycle_on_s, slice_s), slices(st.cycle_off_s, slice_s)
    bon, boff = slices(st.burst_on_s, slice_s), slices(st.burst_off_s, slice_s)
    lin = linear(st.equation, st.equation_form) if st.equation else None

    def on(k: int) -> float:
        if st.equation:
            if lin is None:
                raise EquationError("not linear")
            return lin[0] * (k * slice_s - st.start_s) + lin[1]
        return st.current_on_A * 1e9

    off, burst_off = st.current_off_A * 1e9, st.current_burst_off_A * 1e9
    out = np.zeros(n_slices)
    active, cyc, bur, cs, bs, ac = False, True, True, 0, 0, 0.0
    for k in range(n_slices):
        inside = st.always_active or (s0 <= k <= s1)
        if not active and inside:
            active, ac, cs, bs = True, on(k), k, k
        elif active and not inside:
            active = False
        if active:
            if bur and cyc and k - cs >= con:
                cyc, cs, ac = False, k, off
            elif bur and not cyc and k - cs >= coff:
                cyc, cs, ac = True, k, on(k)
            if bur and k - bs >= bon:
                cyc, bur, bs, ac = False, False, k, burst_off
            elif not bur and k - bs >= boff:
                cyc, bur, bs, cs, ac = True, True, k, k, on(k)
            elif st.current_type == "Tonic" and st.equation:
                ac = on(k)
            out[k] = ac
        if not inside and not active and k > s1 and not st.always_active:
            break
    return out


def _clean(x: float) -> float:
    """``x`` at 12 significant digits (times such as 3·0.2 = 0.6000000000000001 ms read 0.6)."""
    return float(f"{x:.12g}") if math.isfinite(x) else x


def _segments(v: np.ndarray) -> list[tuple[int, int, float]]:
    """Runs (first step, end step exclusive, value) of equal non-zero values."""
    out = []
    n = len(v)
    if n == 0:
        return out
    change = np.flatnonzero(v[1:] != v[:-1]) + 1
    bounds = np.concatenate(([0], change, [n]))
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        if v[a] != 0.0:
            out.append((int(a), int(b), float(v[a])))
    return out


def _periodic(
    segs: list[tuple[int, int, float]], n: int, t: np.ndarray, dt_ms: float
) -> list[dict[str, Any]] | None:
    """A pulse train (on a constant base, if the off value is not 0) for runs that alternate
    between two values with a fixed width and period; None otherwise (the check decides)."""
    vals = {s[2] for s in segs}
    if len(vals) > 2:
        return None
    hi = max(vals, key=abs)
    on = [s for s in segs if s[2] == hi]
    base = [s for s in segs if s[2] != hi]
    if len(on) < 2:
        return None
    width, period = on[0][1] - on[0][0], on[1][0] - on[0][0]
    first, last_end = on[0][0], on[-1][1]
    lo = base[0][2] if base else 0.0
    pulse: dict[str, Any] = {
        "kind": "pulse",
        "value": hi - lo,
        "start": t[first],
        "width": width * dt_ms,
        "period": period * dt_ms,
    }
    if last_end < n:
        pulse["stop"] = t[last_end]
    out = [pulse]
    if base:
        b0, b1 = min(base[0][0], first), max(base[-1][1], last_end)
        c: dict[str, Any] = {"kind": "constant", "value": lo, "start": t[b0]}
        if b1 < n:
            c["stop"] = t[b1]
        out.append(c)
    return out


def _matches(cands: list[dict[str, Any]], v: np.ndarray, t: np.ndarray) -> bool:
    total = np.zeros_like(v)
    for c in cands:
        total += evaluate_stimulus(c, t)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(v))) if len(v) else 1.0)
    return bool(np.all(np.abs(total - v) <= tol))


def express(st: Stimulus, v: np.ndarray, dt_ms: float) -> tuple[list[dict[str, Any]] | None, str]:
    """Project stimuli (canonical units: ms, nA) giving current ``v[j]`` at step j (t = j·dt), or
    (None, reason). The candidates are checked step by step with the project's evaluation."""
    n = len(v)
    t = np.arange(n) * dt_ms
    if not np.any(v != 0.0):
        return [], "no current during the run"
    segs = _segments(v)
    tries: list[list[dict[str, Any]]] = []
    lin = linear(st.equation, st.equation_form) if st.equation else None
    nz = np.flatnonzero(v != 0.0)
    if lin is not None and lin[0] != 0.0:
        a, b = int(nz[0]), int(nz[-1]) + 1
        ramp = {
            "kind": "ramp",
            "start": t[a],
            "stop": t[b] if b < n else math.inf,
            "offset": float(v[a]),
            "slope": lin[0] / 1000.0,
        }
        tries.append([ramp])
    periodic = _periodic(segs, n, t, dt_ms)
    if periodic is not None:
        tries.append(periodic)
    if len(segs) <= MAX_SEGMENTS:
        cands = []
        for a, b, val in segs:
            c: dict[str, Any] = {"kind": "constant", "value": val, "start": t[a]}
            if b < n:
                c["stop"] = t[b]
            cands.append(c)
        tries.append(cands)
    for cands in tries:
        cleaned = [{k: (_clean(x) if isinstance(x, float) else x) for k, x in c.items()} for c in cands]
        for version in (cleaned, cands):
            if _matches(version, v, t):
                return version, ""
    return None, "its time course is none of constant, pulse train or ramp at the steps of the run"
