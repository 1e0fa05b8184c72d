"""The neural kernel as it was before the single-pass rewrite (commit 99a10b1): the baseline
that benchmarks/kernel.py and benchmarks/body.py measure the current kernel against, in the
same process. Not used by the package."""
from __future__ import annotations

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

    ``work`` is a (4, max(N, n_cls)) scratch array: next V, injected current, g_Na, g_Na·E_Na and
    activations share it so that nothing is allocated here. ``ch_vals[k, c]`` is the current (nA)
    of input channel c during step k; ``rec_phase`` counts steps since the last recorded row.
    """
    n = V.shape[0]
    n_cls = cls_pre.shape[0]
    n_ch = ch_ptr.shape[0] - 1
    n_nap = nap_idx.shape[0]
    n_rec = rec_idx.shape[0]
    Vn = work[0]
    I_in = work[1]
    gna = work[2]
    gnaE = work[3]
    act = work[4]
    rows = 0
    syn_g = syn_w[0]
    syn_gE = syn_w[1]
    for k in range(n_steps):
        # activations of the synapse classes, from the previous state
        for c in prange(n_cls):
            x = (V[cls_pre[c]] - cls_par[0, c]) * cls_par[1, c]
            if x < 0.0:
                x = 0.0
            elif x > 1.0:
                x = 1.0
            act[c] = x
        # injected current
        for i in prange(n):
            I_in[i] = I_ext[i] + nrn[NRN_IBIAS, i]
        if n_ch > 0:
            for c in range(n_ch):
                v = ch_vals[k, c]
                for j in range(ch_ptr[c], ch_ptr[c + 1]):
                    I_in[ch_idx[j]] += v
        # persistent sodium conductance with m = m_inf(V)
        for q in prange(n_nap):
            i = nap_idx[q]
            m = 1.0 / (1.0 + nap_par[NAP_KM, q] * np.exp(nap_par[NAP_SM, q] * (nap_par[NAP_EM, q] - V[i])))
            g = nap_par[NAP_G, q] * m * h[q]
            gna[i] = g
            gnaE[i] = g * nap_par[NAP_E, q]
        # membrane
        for i in prange(n):
            # four independent partial sums break the floating-point add dependency chain
            # (a fixed order: results are bit-identical from run to run)
            g0 = g1 = g2 = g3 = 0.0
            e0 = e1 = e2 = e3 = 0.0
            s = indptr[i]
            end = indptr[i + 1]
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
            G = nrn[NRN_GM, i] + gs + gna[i]
            Itot = nrn[NRN_GMER, i] + Is + gnaE[i] + I_in[i]
            Vinf = Itot / G
            Vn[i] = Vinf + (V[i] - Vinf) * np.exp(-G * dt / nrn[NRN_C, i])
        # sodium inactivation, from the previous V
        for q in prange(n_nap):
            i = nap_idx[q]
            z = nap_par[NAP_KH, q] * np.exp(nap_par[NAP_SH, q] * (nap_par[NAP_EH, q] - V[i]))
            hinf = 1.0 / (1.0 + z)
            tau = nap_par[NAP_TAU, q] * hinf * np.sqrt(z)
            h[q] = hinf + (h[q] - hinf) * np.exp(-dt / tau)
        for i in prange(n):
            V[i] = Vn[i]
        rec_phase += 1
        if n_rec > 0 and rec_phase >= rec_every:
            rec_phase = 0
            for r in range(n_rec):
                rec_out[rows, r] = V[rec_idx[r]]
            rows += 1
    return rows


baseline_run_steps = njit(cache=True, nogil=True)(_steps)

