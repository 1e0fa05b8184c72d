"""An independent plain-numpy transcription of AnimatLab 2's IntegrateFireSim update, for tests.

It runs a parsed AnimatLab file (the element model of :mod:`sns_compiler.importers.animatlab`)
directly, without the project's compiler or kernel, following AnimatLab's own update as its
simulator performs it (NeuroRoboticTech/AnimatLabPublicSource, IntegrateFireSim and AnimatSim):

* every quantity is per unit of the neuron's Size: the leak conductance is 1, chemical synaptic
  and calcium conductances are added as given, injected currents are divided by Size;
* in each step all neurons read the previous step's state (potentials, M and H);
* graded synapse: G = SynAmp·clip((V_pre − ThreshV)/(SaturateV − ThreshV), 0, 1), its current
  G·(Equil − V_rest,post) relative to rest;
* persistent (calcium-named) current g = GMaxCa·M·H with the M and H of the previous step, current
  g·(CaEquilPot − V_rest); then M and H move towards x∞ = 1/(1 + z) with
  Δx = (x∞ − x)·(1 − exp(−dt/τ)), τ = x∞·√z·T, z_M = exp(−S_M·(V − V_M)),
  z_H = 0.5·exp(−S_H·(V − V_H));
* membrane: G_tot = 1 + G_syn + g, DCE = exp(−G_tot·dt/TimeConst),
  E ← E·DCE + I_tot·(1 − DCE)/G_tot with E = V − V_rest;
* a disabled neuron is "zapped": not updated, its synapses skipped;
* initial state V = V_rest, M = H = 0 (or V_rest + 7.408 mV, M = 0.0945, H = 0.0208 for a
  bursting neuron with BurstInitAtBottom);
* the module's step is the simulation's smallest step times the nearest whole ratio, values the
  simulator reads as single precision (time steps, gate parameters, stimulus numbers) are rounded
  to float32 here as there;
* a current stimulus runs AnimatLab's cycle/burst state machine per time slice, active from
  slice round(StartTime/dt) to round(EndTime/dt) inclusive; an equation is evaluated at
  t = slice·dt − StartTime (s) and gives nA.
"""

from __future__ import annotations

import math

import numpy as np

from sns_compiler.importers.animatlab.equation import linear
from sns_compiler.importers.animatlab.model import NeuralModule, Project, Stimulus

#: round what AnimatLab reads as single precision (set False to compare with double precision)
SINGLE = {"on": True}


def f32(x: float) -> float:
    """``x`` rounded to single precision, as AnimatLab's float fields hold it."""
    return float(np.float32(x)) if SINGLE["on"] else float(x)


def module_step_s(proj: Project, mod: NeuralModule) -> tuple[float, int]:
    """(the simulation's time slice in s, slices per step of ``mod``), as AnimatLab derives them."""
    steps = [f32(m.time_step_s) for m in proj.modules if m.time_step_s > 0]
    if proj.physics_step_s > 0:
        steps.append(f32(proj.physics_step_s))
    slice_s = min(steps)
    ratio = int(f32(mod.time_step_s) / slice_s + 0.5)
    return slice_s, max(ratio, 1)


_OPS = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "^": lambda a, b: a**b,
}
_FUNCS = {"sin": math.sin, "cos": math.cos, "exp": math.exp, "sqrt": math.sqrt, "abs": abs}


def equation_value(text: str, form: str, t: float) -> float:
    """A stimulus equation's value (nA) at ``t`` (s): postfix evaluated on a stack as the
    simulator does; an infix (GUI) equation only when linear (the GUI converts it to postfix)."""
    if form == "postfix":
        stack: list[float] = []
        for tok in (x.strip() for x in text.split(",")):
            if tok in _OPS:
                b, a = stack.pop(), stack.pop()
                stack.append(_OPS[tok](a, b))
            elif tok.lower() == "t":
                stack.append(t)
            elif tok.lower() in _FUNCS:
                stack.append(_FUNCS[tok.lower()](stack.pop()))
            else:
                stack.append(float(tok))
        (value,) = stack
        return value
    lin = linear(text, form)
    if lin is None:
        raise NotImplementedError(f"non-linear infix equation {text!r}")
    return lin[0] * t + lin[1]


def stimulus_series(st: Stimulus, slice_s: float, n_slices: int) -> np.ndarray:
    """Current (nA) that stimulus ``st`` injects during each time slice."""
    L = lambda x: int(f32(x) / slice_s + 0.5)  # noqa: E731 ((long)(x / TimeStep + 0.5))
    s0, s1 = L(st.start_s), L(st.end_s)
    con, coff, bon, boff = L(st.cycle_on_s), L(st.cycle_off_s), L(st.burst_on_s), L(st.burst_off_s)

    def on(k: int) -> float:
        if st.equation:
            return equation_value(st.equation, st.equation_form, k * slice_s - f32(st.start_s))
        return f32(st.current_on_A) * 1e9

    out = np.zeros(n_slices)
    active, cyc, bur, cs, bs, ac, ext = False, True, True, 0, 0, 0.0, 0.0
    for k in range(n_slices):
        inside = st.always_active or (s0 <= k <= s1)
        if st.enabled:
            if not active and inside:
                active, ac, cs, bs = True, on(k), k, k
                ext += ac
            elif active and not inside:
                active = False
                ext -= ac
            if active:
                if bur and cyc and k - cs >= con:
                    cyc, cs = False, k
                    ext, ac = ext - ac + f32(st.current_off_A) * 1e9, f32(st.current_off_A) * 1e9
                elif bur and not cyc and k - cs >= coff:
                    cyc, cs = True, k
                    new = on(k)
                    ext, ac = ext - ac + new, new
                if bur and k - bs >= bon:
                    cyc, bur, bs = False, False, k
                    v = f32(st.current_burst_off_A) * 1e9
                    ext, ac = ext - ac + v, v
                elif not bur and k - bs >= boff:
                    cyc, bur, bs, cs = True, True, k, k
                    new = on(k)
                    ext, ac = ext - ac + new, new
                elif st.current_type == "Tonic" and st.equation:
                    new = on(k)
                    ext, ac = ext - ac + new, new
        out[k] = ext
    return out


def run(
    proj: Project,
    mod: NeuralModule,
    duration_s: float,
    tonic_override: dict[str, float] | None = None,
    m_tau_constant: float | None = None,
    single: bool = True,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Simulate ``mod`` for ``duration_s``; returns (t in ms at the start of each step,
    {neuron ID: V in mV at the end of each step}). ``tonic_override``: name → TonicStimulus (nA).

    ``m_tau_constant``: None for AnimatLab's τ_M = T·M∞·√z; a factor c for the constant
    τ_M = c·T instead (the network language's constant tau_m, to check the project's kernel on
    exactly the model the importer wrote). ``single``: round single-precision fields as AnimatLab
    does (False: keep the file's decimal values, as the importer writes them).
    """
    SINGLE["on"] = single
    slice_s, ratio = module_step_s(proj, mod)
    dt = slice_s * ratio * 1000.0  # ms, in double from the single-precision step
    n_steps = int(round(duration_s / (slice_s * ratio)))
    ns = mod.neurons
    idx = {n.id: i for i, n in enumerate(ns)}
    N = len(ns)
    Vr = np.array([n.resting_mV for n in ns])
    size = np.array([n.size for n in ns])
    tau = np.array([n.time_const_ms for n in ns])
    tonic = np.array([(tonic_override or {}).get(n.name, n.tonic_nA) for n in ns])
    gmax = np.array([n.gmax_ca for n in ns])
    VM = np.array([f32(n.m_mid_mV) for n in ns])
    SM = np.array([f32(n.m_slope) for n in ns])
    TM = np.array([f32(n.m_tau_ms) for n in ns])
    VH = np.array([f32(n.h_mid_mV) for n in ns])
    SH = np.array([f32(n.h_slope) for n in ns])
    TH = np.array([f32(n.h_tau_ms) for n in ns])
    bottom = np.array([n.gmax_ca > 0 and n.init_at_bottom for n in ns])
    V = np.where(bottom, Vr + 7.408, Vr)
    M = np.where(bottom, 0.0945, 0.0)
    H = np.where(bottom, 0.0208, 0.0)
    # a disabled ("zapped") neuron is skipped: it is not updated and its synapses are ignored
    on = np.array([n.enabled for n in ns])
    syn = [
        (idx[c.source_id], idx[c.target_id], mod.synapse_types[c.type_id])
        for c in mod.connections
        if mod.synapse_types[c.type_id].syn_kind == "nonspiking"
        and on[idx[c.source_id]]
        and on[idx[c.target_id]]
    ]
    ext = np.zeros((n_steps, N))
    for st in proj.stimuli:
        if st.stim_type == "Current" and st.target_id in idx:
            series = stimulus_series(st, slice_s, n_steps * ratio)
            ext[:, idx[st.target_id]] += series[ratio - 1 :: ratio][:n_steps]
    out = np.empty((n_steps, N))
    for k in range(n_steps):
        Gs = np.zeros(N)
        Is = np.zeros(N)
        for pre, post, t in syn:
            G = t.amp_uS
            v = V[pre]
            if v <= t.thresh_mV:
                G = 0.0
            elif v < t.saturate_mV:
                G = G * (v - t.thresh_mV) / (t.saturate_mV - t.thresh_mV)
            if G == 0.0:
                continue
            Gs[post] += G
            Is[post] += G * (t.equil_mV - Vr[post])
        stim = (tonic + ext[k]) / size
        gCa = np.where(gmax > 0, gmax * M * H, 0.0)
        iCa = gCa * (mod.ca_equil_mV - Vr)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            z = np.exp(-SM * (V - VM))
            Minf = 1 / (1 + z)
            tm = Minf * np.sqrt(z) * TM if m_tau_constant is None else m_tau_constant * TM + 0.0 * V
            dM = (Minf - M) * (1 - np.exp(-dt / tm))
            z = np.exp(-SH * (V - VH)) * 0.5
            Hinf = 1 / (1 + z)
            th = Hinf * np.sqrt(z) * TH
            dH = (Hinf - H) * (1 - np.exp(-dt / th))
        M = np.where(gmax > 0, M + dM, M)
        H = np.where(gmax > 0, H + dH, H)
        Gt = 1 + Gs + gCa
        DCE = np.exp(-Gt * dt / tau)
        E = (V - Vr) * DCE + (stim + iCa + Is) * (1 - DCE) / Gt
        V = np.where(on, E + Vr, V)
        out[k] = V
    t = np.arange(n_steps) * dt
    SINGLE["on"] = True
    return t, {n.id: out[:, i] for i, n in enumerate(ns)}


def period_s(t_ms: np.ndarray, v: np.ndarray, level: float, after_ms: float) -> float:
    """Mean interval (s) between upward crossings of ``level`` after ``after_ms``; NaN if < 3."""
    up = np.flatnonzero((v[:-1] < level) & (v[1:] >= level))
    tc = t_ms[up + 1]
    tc = tc[tc > after_ms]
    if len(tc) < 3:
        return math.nan
    return float(np.mean(np.diff(tc))) / 1000.0
