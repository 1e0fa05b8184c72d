"""numba kernels: exponential-Euler stepping of non-spiking SNS neurons with graded synapses.

Membrane (all neurons updated from the previous step's state, conductances held over the step):

    G_tot = G_m + Σ g·a + g_Na,    I_tot = G_m·E_r + Σ g·a·E_syn + g_Na·E_Na + I_bias + I_ext
    V∞ = I_tot / G_tot,            V ← V∞ + (V − V∞)·exp(−G_tot·dt / C)

which is exact for conductances constant over the step (as AnimatLab computes it) and
unconditionally stable. Each neuron's decay factor exp(−G·dt/C) is cached and recomputed only
when G changes (exact). Synaptic activation a = clip((V_pre − E_lo)/(E_hi − E_lo), 0, 1) is computed
once per *activation class* (distinct presynaptic neuron and thresholds), so each synapse streams
only a class index and two numbers (g and g·E_syn): 20 bytes. NaP: g_Na = G_Na·m∞(V)·h with m
instantaneous and h ← h∞ + (h − h∞)·exp(−dt/τ_h(V)). Units: mV, nA, µS, nF, ms.
"""

from __future__ import annotations

import types

import numpy as np
from numba import njit, prange

# Row layout of the packed parameter arrays.
NRN_C, NRN_GM, NRN_GMER, NRN_IBIAS = 0, 1, 2, 3
NAP_G, NAP_E, NAP_SM, NAP_EM, NAP_KM, NAP_SH, NAP_EH, NAP_KH, NAP_TAU = range(9)


def _steps(
    n_steps: int,
    dt: float,
    V: np.ndarray,
    h: np.ndarray,
    nrn: np.ndarray,
    I_ext: np.ndarray,
    cls_pre: np.ndarray,
    cls_par: np.ndarray,
    indptr: np.ndarray,
    syn_cls: np.ndarray,
    syn_w: np.ndarray,
    nap_idx: np.ndarray,
    nap_par: np.ndarray,
    ch_vals: np.ndarray,
    ch_ptr: np.ndarray,
    ch_idx: np.ndarray,
    rec_idx: np.ndarray,
    rec_every: int,
    rec_out: np.ndarray,
    rec_phase: int,
    work: np.ndarray,
) -> int:
    """Advance ``n_steps``; returns the number of rows written to ``rec_out``.

    ``work`` is a (6, max(N, n_cls)) scratch array from :func:`work_array` (exponent of the
    cached decay factor, channel currents, g_Na, g_Na·E_Na, activations, cached decay factor
    exp(−G·dt/C)) so that nothing is allocated here. The cache is exact: the factor is reused
    only when its exponent is bit-identical to the one it was computed from. ``ch_vals[k, c]``
    is the current (nA) of input channel c during step k; ``rec_phase`` counts steps since the
    last recorded row.
    """
    n = V.shape[0]
    n_cls = cls_pre.shape[0]
    n_ch = ch_ptr.shape[0] - 1
    n_nap = nap_idx.shape[0]
    n_rec = rec_idx.shape[0]
    x_prev = work[0]
    decay = work[5]
    I_ch = work[1]
    gna = work[2]
    gnaE = work[3]
    act = work[4]
    rows = 0
    syn_g = syn_w[0]
    syn_gE = syn_w[1]
    C = nrn[NRN_C]
    G_m = nrn[NRN_GM]
    GmEr = nrn[NRN_GMER]
    I_bias = nrn[NRN_IBIAS]
    for k in range(n_steps):
        # activations of the synapse classes, from the previous state
        for c in prange(n_cls):
            x = (V[cls_pre[c]] - cls_par[0, c]) * cls_par[1, c]
            if x < 0.0:
                x = 0.0
            elif x > 1.0:
                x = 1.0
            act[c] = x
        # input-channel currents (only their targets are touched; work[1] is zero elsewhere)
        if n_ch > 0:
            for j in range(ch_ptr[n_ch]):
                I_ch[ch_idx[j]] = 0.0
            for c in range(n_ch):
                v = ch_vals[k, c]
                for j in range(ch_ptr[c], ch_ptr[c + 1]):
                    I_ch[ch_idx[j]] += v
        # persistent sodium, all from the previous state: g_Na = G·m∞(V)·h, then h's update
        for q in prange(n_nap):
            i = nap_idx[q]
            Vi = V[i]
            m = 1.0 / (1.0 + nap_par[NAP_KM, q] * np.exp(nap_par[NAP_SM, q] * (nap_par[NAP_EM, q] - Vi)))
            g = nap_par[NAP_G, q] * m * h[q]
            gna[i] = g
            gnaE[i] = g * nap_par[NAP_E, q]
            z = nap_par[NAP_KH, q] * np.exp(nap_par[NAP_SH, q] * (nap_par[NAP_EH, q] - Vi))
            hinf = 1.0 / (1.0 + z)
            tau = nap_par[NAP_TAU, q] * hinf * np.sqrt(z)
            if tau > 0.0:
                h[q] = hinf + (h[q] - hinf) * np.exp(-dt / tau)
            else:  # z underflowed (V far below E_h): τ_h → 0, h jumps to h∞ (= 1)
                h[q] = hinf
        # membrane, in place: neuron i reads only its own V and the values computed above
        for i in prange(n):
            # four independent partial sums break the floating-point add dependency chain
            # (a fixed order: results are bit-identical from run to run)
            s = indptr[i]
            end = indptr[i + 1]
            cnt = end - s
            if cnt == 1:
                # the commonest row of an SNS: one synapse (same sums as the general case)
                a0 = act[syn_cls[s]]
                gs = syn_g[s] * a0
                Is = syn_gE[s] * a0
            else:
                g0 = g1 = g2 = g3 = 0.0
                e0 = e1 = e2 = e3 = 0.0
                while s + 4 <= end:
                    a0 = act[syn_cls[s]]
                    a1 = act[syn_cls[s + 1]]
                    a2 = act[syn_cls[s + 2]]
                    a3 = act[syn_cls[s + 3]]
                    g0 += syn_g[s] * a0
                    g1 += syn_g[s + 1] * a1
                    g2 += syn_g[s + 2] * a2
                    g3 += syn_g[s + 3] * a3
                    e0 += syn_gE[s] * a0
                    e1 += syn_gE[s + 1] * a1
                    e2 += syn_gE[s + 2] * a2
                    e3 += syn_gE[s + 3] * a3
                    s += 4
                while s < end:
                    a0 = act[syn_cls[s]]
                    g0 += syn_g[s] * a0
                    e0 += syn_gE[s] * a0
                    s += 1
                gs = (g0 + g1) + (g2 + g3)
                Is = (e0 + e1) + (e2 + e3)
            G = G_m[i] + gs + gna[i]
            Itot = GmEr[i] + Is + gnaE[i] + ((I_ext[i] + I_bias[i]) + I_ch[i])
            Vinf = Itot / G
            # the decay factor only changes with G: most neurons sit below their synapses'
            # thresholds or saturate them, so their G repeats and exp is not called again
            x = -G * dt / C[i]
            if x != x_prev[i]:
                x_prev[i] = x
                decay[i] = np.exp(x)
            V[i] = Vinf + (V[i] - Vinf) * decay[i]
        rec_phase += 1
        if n_rec > 0 and rec_phase >= rec_every:
            rec_phase = 0
            for r in range(n_rec):
                rec_out[rows, r] = V[rec_idx[r]]
            rows += 1
    return rows


run_steps = njit(cache=True, nogil=True)(_steps)
run_steps.__doc__ = _steps.__doc__

_parallel_kernel = None


def parallel_run_steps():
    """The same kernel with its neuron and class loops spread over threads (opt-in).

    Pays only on dedicated cores for large steps (benchmarks/kernel.py measures it); the OpenMP
    threading layer is pinned, since numba's workqueue fallback costs ~0.1 ms per parallel loop.
    """
    global _parallel_kernel
    if _parallel_kernel is None:
        import numba

        if numba.config.THREADING_LAYER in ("default", "safe", "threadsafe", "forksafe"):
            numba.config.THREADING_LAYER = "omp"
        # a function object of its own (same code, its own name), so that numba's on-disk cache
        # keeps the parallel compilation apart from the serial one: compiled once per machine,
        # not in every process (about 2 s)
        fn = types.FunctionType(_steps.__code__, _steps.__globals__, "_steps_parallel")
        fn.__qualname__ = "_steps_parallel"
        _parallel_kernel = njit(parallel=True, nogil=True, cache=True)(fn)
    return _parallel_kernel


def work_array(n_neurons: int, n_classes: int) -> np.ndarray:
    """Scratch space for :func:`run_steps`: zeroed (g_Na of non-NaP neurons and channel
    currents of non-targets stay 0) but for the decay cache, which starts empty (NaN)."""
    w = np.zeros((6, max(n_neurons, n_classes, 1)), dtype=np.float64)
    w[0] = np.nan  # no decay factor cached yet
    return w
