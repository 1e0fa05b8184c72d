"""A batched kernel: K variants of one network (same structure, other values) stepped together.

The variants share the synapse structure (CSR ``indptr``, ``syn_cls``, ``cls_pre``, NaP and input
channel indices); only values differ: neuron parameters, thresholds, weights, NaP parameters,
initial states and stimuli. The state is laid out neuron-major with the variant fastest —
``V[i, k]`` — so one pass over the synapse structure serves all K variants and the inner loop over
k is contiguous. Each variant's arithmetic is the serial kernel's (:mod:`sns_compiler.kernel`)
operation for operation (same partial sums, same order), so its trajectory is the one a
:class:`~sns_compiler.simulator.Simulator` computes, bit for bit.

The kernel takes the serial kernel's bundles: a :class:`~sns_compiler.kernel.NetArrays` of the
shared structure with the values stacked (:func:`batched_net_arrays`), a :class:`BatchedState`
of the (N, K) arrays and a :class:`~sns_compiler.kernel.StepInputs`.

:class:`BatchedSimulator` is the user-facing class: K compiled networks in, K
:class:`~sns_compiler.simulator.Recording` out. Units: mV, nA, µS, nF, ms.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from . import fileio
from . import kernel as _kernel
from .compiler import CompiledNetwork
from .errors import SNSError
from .kernel import (
    NAP_E,
    NAP_EH,
    NAP_EM,
    NAP_G,
    NAP_KH,
    NAP_KM,
    NAP_SH,
    NAP_SM,
    NAP_TAU,
    NRN_C,
    NRN_GM,
    NRN_GMER,
    NRN_IBIAS,
    NetArrays,
    StepInputs,
)
from .simulator import Recording, Simulator
from .stimuli import channel_currents

#: row of the NaP m-gate time constant τ_m (ms) in nap_par, -1 where the kernel has no m-gate
TAUM_ROW = int(getattr(_kernel, "NAP_TAUM", -1))
#: row of τ_m,max (ms) of the voltage-dependent m time constant, -1 where the kernel has none
TAUMMAX_ROW = int(getattr(_kernel, "NAP_TAUMMAX", -1))
#: arrays that must be identical for two compiled networks to share one batch
STRUCTURE_FIELDS = ("indptr", "syn_cls", "cls_pre", "nap_idx", "ch_ptr", "ch_idx")
#: rows of the float scratch (see :func:`_batched_core`): decay cache's exponent, channel
#: currents, g_Na, g_Na·E_Na, activations, decay factors, V∞, the decay factors' exponents
WORK_ROWS = 8
#: rows of the NaP stages' scratch: the m∞ and h∞ exponents (then their exps), τ_h, −dt/τ_h
#: (then its exp), τ_m, −dt/τ_m (then its exp), m∞, h∞
NAP_WORK_ROWS = 8


def structure_difference(a: CompiledNetwork, b: CompiledNetwork) -> str:
    """'' if ``a`` and ``b`` can be batched together, else the first field that differs."""
    if a.names != b.names:
        return "names"
    if a.input_names != b.input_names:
        return "input_names"
    if a.nap_par.shape[0] != b.nap_par.shape[0]:
        return "nap_par rows"
    for f in STRUCTURE_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        if x is not y and (x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes()):
            return f
    return ""


class BatchedState(NamedTuple):
    """What the batched kernel updates in place: the state of K variants, variant fastest."""

    V: np.ndarray  # (N, K) membrane potentials (mV)
    h: np.ndarray  # (n_nap, K) NaP inactivation
    m: np.ndarray  # (n_nap, K) NaP activation (= m∞(V) where τ_m = τ_m,max = 0)
    I_ext: np.ndarray  # (N, K) external current (nA), read only
    work: np.ndarray  # (WORK_ROWS, max(N, n_cls), K) float scratch, from batched_work
    nwork: np.ndarray  # (NAP_WORK_ROWS, max(n_nap, 1), K) float scratch of the NaP stages
    acc: np.ndarray  # (8, K) scratch for the partial sums
    iwork: np.ndarray  # int64[N + K] scratch


def batched_net_arrays(
    ref: CompiledNetwork, nrn: np.ndarray, cls_par: np.ndarray, syn_w: np.ndarray, nap_par: np.ndarray
) -> NetArrays:
    """A :class:`~sns_compiler.kernel.NetArrays` of K variants of ``ref``: its structure arrays
    (``cls_pre``, ``indptr``, ``syn_cls``, ``nap_idx``) with the variants' values stacked along a
    last axis: ``nrn`` (4, N, K), ``cls_par`` (2, n_cls, K), ``syn_w`` (2, S, K) or (2, S, 1)
    when all variants share their weights, ``nap_par`` (rows, n_nap, K). The batched kernel
    sums every row synapse by synapse, so the serial kernel's row layout is left empty."""
    i64 = np.zeros(0, dtype=np.int64)
    return NetArrays(
        nrn, ref.cls_pre, cls_par, ref.indptr, ref.syn_cls, syn_w, ref.nap_idx, nap_par,
        np.zeros(0, dtype=np.int32), i64, np.zeros((2, 0)), i64, i64, i64, np.zeros(1, dtype=np.int64),
        np.zeros(1, dtype=np.uint64), np.zeros(0), np.zeros(0, dtype=np.uint32), np.zeros(0),
        np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.uint64), i64, np.zeros(0, dtype=np.uint32),
        np.zeros(0), np.zeros(1),
    )


@njit(inline="always", error_model="numpy")
def _tail(s, end, K, shared, syn_cls, syn_g, syn_gE, act, g0, e0):  # pragma: no cover - compiled
    """Synapses ``s`` to ``end`` added one by one to the first partial sums ``g0``, ``e0``."""
    while s < end:
        c0 = syn_cls[s]
        if shared:
            w0 = syn_g[s, 0]
            f0 = syn_gE[s, 0]
            for k in range(K):
                a0 = act[c0, k]
                g0[k] += w0 * a0
                e0[k] += f0 * a0
        else:
            for k in range(K):
                a0 = act[c0, k]
                g0[k] += syn_g[s, k] * a0
                e0[k] += syn_gE[s, k] * a0
        s += 1


def _batched_core(
    n_steps: int,
    dt: float,
    V: np.ndarray,
    h: np.ndarray,
    m: np.ndarray,
    taum_row: int,
    taummax_row: int,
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
    row0: int,
    rec_phase: int,
    work: np.ndarray,
    nwork: np.ndarray,
    acc: np.ndarray,
    iwork: np.ndarray,
) -> int:
    """The body of :func:`run_steps_batched`, on the bundles' arrays one by one: the same body
    taking the bundles (and reading their fields into locals first) compiled to a 20 % slower
    step of the CPG at K = 1 (measured; the cause in numba's code was not traced).
    Advances all K variants ``n_steps``; returns the number of rows written to ``rec_out``.

    Shapes (K variants last): ``V`` (N, K) mV, ``h`` and ``m`` (n_nap, K) NaP gates (``m`` is
    a state where τ_m = ``nap_par[taum_row]`` > 0 or τ_m,max = ``nap_par[taummax_row]`` > 0, with
    τ_m(V) = τ_m,max·m∞·√z_m, else m∞(V); a row -1: the kernel has no such parameter),
    ``nrn`` (4, N, K),
    ``I_ext`` (N, K) nA, ``cls_par`` (2, n_cls, K), ``syn_w`` (2, S, K) or (2, S, 1) when all
    variants share their weights (then read once per synapse), ``nap_par``
    (rows, n_nap, K), ``ch_vals`` (n_steps, n_ch, K) nA, ``rec_out`` (K, rows, n_rec), written
    from row ``row0`` on (each variant's recording contiguous).
    Scratch from :func:`batched_work`: ``work`` (WORK_ROWS, max(N, n_cls), K), ``nwork``
    (NAP_WORK_ROWS, max(n_nap, 1), K), ``acc`` (8, K) for the partial sums, ``iwork``
    int64[N + K]. The arithmetic per variant is that of :func:`sns_compiler.kernel.run_steps`.

    Each step in stages, so that the loops over k without an exponential vectorise across the
    variants and the exponentials (libm's, scalar, as the serial kernel's) run in tight loops of
    their own: the activations; the NaP gates' exponents, their exps, the gates' steady states,
    g_Na and the exponents of the gates' updates; the synaptic sums, V∞ and the exponent of the
    decay factor of every neuron; the exps of the gates' updates and of the decay factors; then
    h, m and V. A NaP neuron's G changes at every step (g_Na does), so its decay factor is
    computed at every step; the other neurons' are cached (exact: recomputed where the exponent
    changed, the changed ones listed without a branch).
    """
    n = V.shape[0]
    K = V.shape[1]
    n_cls = cls_pre.shape[0]
    n_ch = ch_ptr.shape[0] - 1
    n_nap = nap_idx.shape[0]
    n_rec = rec_idx.shape[0]
    x_prev = work[0]
    I_ch = work[1]
    gna = work[2]
    gnaE = work[3]
    act = work[4]
    decay = work[5]
    vinf = work[6]
    xd = work[7]
    e_m = nwork[0]  # S_m·(E_m − V), then its exp
    e_h = nwork[1]
    tau_h = nwork[2]
    u_h = nwork[3]  # −dt/τ_h, then its exp
    tau_m = nwork[4]
    u_m = nwork[5]
    minf_a = nwork[6]
    hinf_a = nwork[7]
    g0 = acc[0]
    g1 = acc[1]
    g2 = acc[2]
    g3 = acc[3]
    e0 = acc[4]
    e1 = acc[5]
    e2 = acc[6]
    e3 = acc[7]
    syn_g = syn_w[0]
    syn_gE = syn_w[1]
    shared = syn_w.shape[2] == 1
    C = nrn[NRN_C]
    G_m = nrn[NRN_GM]
    GmEr = nrn[NRN_GMER]
    I_bias = nrn[NRN_IBIAS]
    lo = cls_par[0]
    inv = cls_par[1]
    # neurons whose decay factor is cached (no NaP channel) and the changed entries' list
    cached = iwork[:n]
    changed = iwork[n:]
    for i in range(n):
        cached[i] = 1
    for q in range(n_nap):
        cached[nap_idx[q]] = 0
    # does any variant have an m-gate state (τ_m or τ_m,max > 0)?
    has_m = False
    for q in range(n_nap):
        for k in range(K):
            tm = nap_par[taum_row, q, k] if taum_row >= 0 else 0.0
            tmm = nap_par[taummax_row, q, k] if taummax_row >= 0 else 0.0
            if tm > 0.0 or tmm > 0.0:
                has_m = True
    rows = 0
    # recorded rows are staged (row, neuron, variant: one step's values contiguous) and written
    # to each variant's contiguous recording a block of rows at a time: written straight, every
    # step touched K cache lines of rec_out (measured 5 of 55 ns per variant-step, CPG, K = 64)
    n_stage = max(1, min(64, 32768 // max(1, n_rec * K)))
    stage = np.empty((n_stage if n_rec > 0 else 0, n_rec, K))
    staged = 0
    for step in range(n_steps):
        for c in range(n_cls):
            p = cls_pre[c]
            for k in range(K):
                x = (V[p, k] - lo[c, k]) * inv[c, k]
                if x < 0.0:
                    x = 0.0
                elif x > 1.0:
                    x = 1.0
                act[c, k] = x
        if n_ch > 0:
            for j in range(ch_ptr[n_ch]):
                for k in range(K):
                    I_ch[ch_idx[j], k] = 0.0
            for c in range(n_ch):
                for j in range(ch_ptr[c], ch_ptr[c + 1]):
                    t = ch_idx[j]
                    for k in range(K):
                        I_ch[t, k] += ch_vals[step, c, k]
        # persistent sodium: the gates' exponents, their exps (a loop of exps only), then
        # g_Na from the previous gates, the steady states and the exponents of the updates
        for q in range(n_nap):
            i = nap_idx[q]
            for k in range(K):
                e_m[q, k] = nap_par[NAP_SM, q, k] * (nap_par[NAP_EM, q, k] - V[i, k])
                e_h[q, k] = nap_par[NAP_SH, q, k] * (nap_par[NAP_EH, q, k] - V[i, k])
        for q in range(n_nap):
            for k in range(K):
                e_m[q, k] = np.exp(e_m[q, k])
                e_h[q, k] = np.exp(e_h[q, k])
        for q in range(n_nap):
            i = nap_idx[q]
            for k in range(K):
                zm = nap_par[NAP_KM, q, k] * e_m[q, k]
                minf = 1.0 / (1.0 + zm)
                mq = m[q, k] if has_m else minf
                if has_m:
                    tm = nap_par[taum_row, q, k] if taum_row >= 0 else 0.0
                    tmm = nap_par[taummax_row, q, k] if taummax_row >= 0 else 0.0
                    if not (tm > 0.0 or tmm > 0.0):
                        mq = minf
                    if tmm > 0.0:  # τ_m(V) of τ_h's form; 0 where z_m underflows
                        tm = tmm * minf * np.sqrt(zm)
                    tau_m[q, k] = tm
                    u_m[q, k] = -dt / tm
                g = nap_par[NAP_G, q, k] * mq * h[q, k]
                gna[i, k] = g
                gnaE[i, k] = g * nap_par[NAP_E, q, k]
                z = nap_par[NAP_KH, q, k] * e_h[q, k]
                hinf = 1.0 / (1.0 + z)
                tau = nap_par[NAP_TAU, q, k] * hinf * np.sqrt(z)
                minf_a[q, k] = minf
                hinf_a[q, k] = hinf
                tau_h[q, k] = tau
                u_h[q, k] = -dt / tau
        # synaptic sums, V∞ and the exponent of the decay factor, neuron by neuron
        for i in range(n):
            s = indptr[i]
            end = indptr[i + 1]
            for k in range(K):
                g0[k] = 0.0
                e0[k] = 0.0
            if end - s >= 4:
                for k in range(K):
                    g1[k] = 0.0
                    g2[k] = 0.0
                    g3[k] = 0.0
                    e1[k] = 0.0
                    e2[k] = 0.0
                    e3[k] = 0.0
                while s + 4 <= end:
                    c0 = syn_cls[s]
                    c1 = syn_cls[s + 1]
                    c2 = syn_cls[s + 2]
                    c3 = syn_cls[s + 3]
                    if shared:  # one weight for all variants: read once per synapse
                        w0 = syn_g[s, 0]
                        w1 = syn_g[s + 1, 0]
                        w2 = syn_g[s + 2, 0]
                        w3 = syn_g[s + 3, 0]
                        f0 = syn_gE[s, 0]
                        f1 = syn_gE[s + 1, 0]
                        f2 = syn_gE[s + 2, 0]
                        f3 = syn_gE[s + 3, 0]
                        for k in range(K):
                            a0 = act[c0, k]
                            a1 = act[c1, k]
                            a2 = act[c2, k]
                            a3 = act[c3, k]
                            g0[k] += w0 * a0
                            g1[k] += w1 * a1
                            g2[k] += w2 * a2
                            g3[k] += w3 * a3
                            e0[k] += f0 * a0
                            e1[k] += f1 * a1
                            e2[k] += f2 * a2
                            e3[k] += f3 * a3
                    else:
                        for k in range(K):
                            a0 = act[c0, k]
                            a1 = act[c1, k]
                            a2 = act[c2, k]
                            a3 = act[c3, k]
                            g0[k] += syn_g[s, k] * a0
                            g1[k] += syn_g[s + 1, k] * a1
                            g2[k] += syn_g[s + 2, k] * a2
                            g3[k] += syn_g[s + 3, k] * a3
                            e0[k] += syn_gE[s, k] * a0
                            e1[k] += syn_gE[s + 1, k] * a1
                            e2[k] += syn_gE[s + 2, k] * a2
                            e3[k] += syn_gE[s + 3, k] * a3
                    s += 4
                _tail(s, end, K, shared, syn_cls, syn_g, syn_gE, act, g0, e0)
                for k in range(K):
                    g0[k] = (g0[k] + g1[k]) + (g2[k] + g3[k])
                    e0[k] = (e0[k] + e1[k]) + (e2[k] + e3[k])
            else:
                # fewer than four synapses: the partial sums 1-3 stay 0, and x + 0 + 0 = x + 0
                _tail(s, end, K, shared, syn_cls, syn_g, syn_gE, act, g0, e0)
                for k in range(K):
                    g0[k] = g0[k] + 0.0
                    e0[k] = e0[k] + 0.0
            for k in range(K):
                G = G_m[i, k] + g0[k] + gna[i, k]
                Itot = GmEr[i, k] + e0[k] + gnaE[i, k] + ((I_ext[i, k] + I_bias[i, k]) + I_ch[i, k])
                vinf[i, k] = Itot / G
                xd[i, k] = -G * dt / C[i, k]
        # the exps of the gates' updates and of the decay factors
        for q in range(n_nap):
            for k in range(K):
                u_h[q, k] = np.exp(u_h[q, k])
        if has_m:
            for q in range(n_nap):
                for k in range(K):
                    u_m[q, k] = np.exp(u_m[q, k])
        for q in range(n_nap):
            i = nap_idx[q]
            for k in range(K):
                decay[i, k] = np.exp(xd[i, k])
        for i in range(n):
            if cached[i]:
                n_changed = 0
                for k in range(K):
                    changed[n_changed] = k
                    n_changed += xd[i, k] != x_prev[i, k]
                for j in range(n_changed):
                    k = changed[j]
                    x = xd[i, k]
                    x_prev[i, k] = x
                    decay[i, k] = np.exp(x)
        # the new state
        for q in range(n_nap):
            for k in range(K):
                hinf = hinf_a[q, k]
                # τ_h = 0 where z underflowed (V far below E_h): h jumps to h∞
                h[q, k] = hinf + (h[q, k] - hinf) * u_h[q, k] if tau_h[q, k] > 0.0 else hinf
        if has_m:
            for q in range(n_nap):
                for k in range(K):
                    minf = minf_a[q, k]
                    m[q, k] = minf + (m[q, k] - minf) * u_m[q, k] if tau_m[q, k] > 0.0 else minf
        else:
            for q in range(n_nap):
                for k in range(K):
                    m[q, k] = minf_a[q, k]
        for i in range(n):
            for k in range(K):
                Vinf = vinf[i, k]
                V[i, k] = Vinf + (V[i, k] - Vinf) * decay[i, k]
        rec_phase += 1
        if n_rec > 0 and rec_phase >= rec_every:
            rec_phase = 0
            for r in range(n_rec):
                ir = rec_idx[r]
                for k in range(K):
                    stage[staged, r, k] = V[ir, k]
            staged += 1
            if staged == n_stage:
                _unstage(stage, staged, rec_out, row0 + rows)
                rows += staged
                staged = 0
    if staged > 0:
        _unstage(stage, staged, rec_out, row0 + rows)
        rows += staged
    return rows


@njit(inline="always")
def _unstage(stage, staged, rec_out, row):  # pragma: no cover - compiled
    """Rows 0..staged of ``stage`` (rows, n_rec, K) into ``rec_out`` (K, rows, n_rec) from ``row`` on."""
    for k in range(stage.shape[2]):
        for j in range(staged):
            for r in range(stage.shape[1]):
                rec_out[k, row + j, r] = stage[j, r, k]


# error_model="numpy": a division by zero gives ±inf (IEEE) instead of a test and an exception
# in every division, which kept the loops over the variants from vectorising; the exponent of
# a gate update with τ = 0 is then -inf, and its exp is not used (the gate jumps to its steady
# state, as in the serial kernel)
_core = njit(cache=True, nogil=True, error_model="numpy")(_batched_core)


def _batched_steps(
    n_steps: int,
    dt: float,
    net: NetArrays,
    st: BatchedState,
    inp: StepInputs,
    taum_row: int,
    taummax_row: int,
    rec_every: int,
    row0: int,
    rec_phase: int,
) -> int:
    """Advance all K variants ``n_steps`` of ``dt`` ms; returns the number of rows written to
    ``inp.rec_out``.

    ``net`` from :func:`batched_net_arrays` (values with the variants last), ``st`` the
    :class:`BatchedState`; ``inp`` as the serial kernel's, with K last or first: ``ch_vals``
    (n_steps, n_ch, K) nA, ``rec_out`` (K, rows, n_rec) mV, written from row ``row0`` on (each
    variant's recording contiguous); ``rec_phase`` counts the steps since the last recorded row.
    ``m`` is a state where τ_m = ``nap_par[taum_row]`` > 0 or τ_m,max = ``nap_par[taummax_row]``
    > 0 (ms), with τ_m(V) = τ_m,max·m∞·√z_m, else m∞(V); a row -1: the network has no such
    parameter. The arithmetic per variant is that of :func:`sns_compiler.kernel.run_steps`.
    """
    return _core(
        n_steps, dt, st.V, st.h, st.m, taum_row, taummax_row, net.nrn, st.I_ext, net.cls_pre,
        net.cls_par, net.indptr, net.syn_cls, net.syn_w, net.nap_idx, net.nap_par, inp.ch_vals,
        inp.ch_ptr, inp.ch_idx, inp.rec_idx, rec_every, inp.rec_out, row0, rec_phase, st.work, st.nwork,
        st.acc, st.iwork,
    )


run_steps_batched = njit(cache=True, nogil=True)(_batched_steps)
run_steps_batched.__doc__ = _batched_steps.__doc__


def batched_work(
    n_neurons: int, n_classes: int, n_nap: int, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scratch for :func:`run_steps_batched`: ``work``, zeroed but for the decay cache (NaN:
    empty), ``nwork`` of the NaP stages and the int64 ``iwork``."""
    w = np.zeros((WORK_ROWS, max(n_neurons, n_classes, 1), k), dtype=np.float64)
    w[0] = np.nan
    return w, np.zeros((NAP_WORK_ROWS, max(n_nap, 1), k)), np.zeros(n_neurons + k, dtype=np.int64)


def _stack(arrays: list[np.ndarray]) -> np.ndarray:
    """K arrays of one shape -> one float64 array with K as the last (contiguous) axis (one
    array repeated where all K are the same object)."""
    a0 = np.asarray(arrays[0], dtype=np.float64)
    if all(a is arrays[0] for a in arrays):
        return np.ascontiguousarray(np.repeat(a0[..., None], len(arrays), axis=-1))
    both = np.array(arrays, dtype=np.float64)  # (K, ...): one copy in C, then K moved last
    return both.transpose((*range(1, both.ndim), 0)).copy()


class BatchedSimulator:
    """K open-loop variants of one network structure, stepped as one (K, N) state.

    ``nets`` must agree in structure (:func:`structure_difference`); their values may all differ.
    :meth:`run` returns what K separate :meth:`Simulator.run` calls would, to the last bit.
    Units: ms, mV, nA.
    """

    def __init__(self, nets: Sequence[CompiledNetwork], dt: float | None = None) -> None:
        """``dt`` (ms) defaults to the first network's, else 0.1 ms."""
        nets = list(nets)
        if not nets:
            raise SNSError.at(None, "a batch needs at least one network", "one or more compiled networks")
        ref = nets[0]
        for j, other in enumerate(nets[1:], start=1):
            diff = structure_difference(ref, other)
            if diff:
                raise SNSError.at(
                    None,
                    f"variant {j} differs from variant 0 in structure ('{diff}')",
                    "variants that differ only in parameter values",
                )
        self.nets = nets
        self.K = len(nets)
        self.dt = float(dt if dt is not None else (ref.dt or 0.1))
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise SNSError.at(None, f"time step {dt} ms is not positive", "dt > 0")
        self.nrn = _stack([n.nrn for n in nets])
        self.cls_par = _stack([n.cls_par for n in nets])
        # weights that all variants share are kept once (streamed once per step for all K)
        same_w = all(n.syn_w is ref.syn_w or np.array_equal(n.syn_w, ref.syn_w) for n in nets[1:])
        self.syn_w = _stack([n.syn_w for n in (nets[:1] if same_w else nets)])
        self.nap_par = _stack([n.nap_par for n in nets])
        self.V0 = _stack([n.V0 for n in nets])
        n = ref.n_neurons
        self._V = np.zeros((n, self.K))
        self.h = np.zeros((ref.nap_idx.shape[0], self.K))
        self.m = np.zeros((ref.nap_idx.shape[0], self.K))
        self._taum_row = TAUM_ROW if self.nap_par.shape[0] > TAUM_ROW >= 0 else -1
        self._taummax_row = TAUMMAX_ROW if self.nap_par.shape[0] > TAUMMAX_ROW >= 0 else -1
        self._I = np.zeros((n, self.K))
        self._no_ch = np.zeros((0, 0, self.K))
        self._no_ptr = np.zeros(1, dtype=np.int64)
        self._no_idx = np.zeros(0, dtype=np.int64)
        self._work, self._nwork, self._iwork = batched_work(n, ref.cls_pre.shape[0], self.h.shape[0], self.K)
        self._acc = np.zeros((8, self.K))
        self._net = batched_net_arrays(ref, self.nrn, self.cls_par, self.syn_w, self.nap_par)
        self._state = BatchedState(self._V, self.h, self.m, self._I, self._work, self._nwork, self._acc,
                                   self._iwork)
        self._entries: dict[tuple, Any] = {}
        self._no_inputs = StepInputs(self._no_ch, self._no_ptr, self._no_idx, self._no_idx, self._no_ch)
        self.reset()

    @property
    def V(self) -> np.ndarray:
        """Membrane potentials (mV) as a read-only (K, N) view."""
        v = self._V.T.view()
        v.flags.writeable = False
        return v

    @property
    def I_ext(self) -> np.ndarray:
        """External currents (nA) as a writeable (K, N) view: ``I_ext[k, i]`` of neuron i in
        variant k, held over each step (as ``Simulator.I_ext``)."""
        return self._I.T

    def advance(self, n_steps: int = 1) -> None:
        """``n_steps`` steps of every variant with the current ``I_ext`` and no stimuli, nothing
        recorded (the entry point for a plant stepped alongside, like ``Simulator.advance``)."""
        n = int(n_steps)
        args = (n, self.dt, self._net, self._state, self._no_inputs, self._taum_row, self._taummax_row,
                1, 0, 0)
        _kernel.call_kernel(run_steps_batched, args, self._entries, ())
        self.steps += n
        self.t = self.steps * self.dt

    def _step(self, n: int, inputs: StepInputs, rec_every: int, rows: int, phase: int) -> int:
        """One call of the batched kernel on this state: ``n`` steps with the input-channel
        currents and recording target ``inputs`` (``ch_vals`` (steps, channels, K) nA, ``rec_out``
        (K, rows, n_rec) mV, written from row ``rows`` on); the number of rows written."""
        args = (n, self.dt, self._net, self._state, inputs, self._taum_row, self._taummax_row,
                rec_every, rows, phase)
        # the compiled entry point of these argument types, found once (kernel.call_kernel)
        ch, out = inputs.ch_vals, inputs.rec_out
        key = (ch.ndim, out.ndim, ch.flags.c_contiguous, out.flags.c_contiguous)
        return _kernel.call_kernel(run_steps_batched, args, self._entries, key)

    def reset(self) -> None:
        """Back to t = 0 for every variant: the state a fresh :class:`Simulator` of each variant
        starts from (V = V0, NaP gates as the simulator sets them), external currents zero."""
        self.t = 0.0
        self.steps = 0
        self._V[:] = self.V0
        self._I[:] = 0.0
        if self.h.shape[0]:
            self.h[:], self.m[:] = _initial_gates_all(self.nets, self.nap_par, self.V0)
        self._work[:] = 0.0
        self._work[0] = np.nan

    def run(
        self,
        duration: float,
        record: list[str] | None = None,
        stimuli: Sequence[list[dict[str, Any]] | None] | None = None,
        record_every: int = 1,
        chunk_steps: int = 20000,
    ) -> list[Recording]:
        """Simulate ``duration`` ms from the current state; one :class:`Recording` per variant.

        ``stimuli[k]`` are variant k's stimuli (None: those of its network file). A variant whose
        state becomes non-finite is re-run alone with :class:`Simulator` from the same start, so
        its recording stops where a separate run's would, with the same message.
        """
        ref = self.nets[0]
        K = self.K
        if not math.isfinite(duration) or duration < 0:
            raise SNSError.at(None, f"duration {duration} ms is not valid", "a positive duration")
        steps_f = duration / self.dt
        if not steps_f <= fileio.limit("steps"):
            raise fileio.limit_error(None, "steps", f"a run of {duration:g} ms at dt = {self.dt:g} ms")
        n_steps = int(round(steps_f))
        # the simulator's name matching, without building a simulator
        rec_idx = Simulator.record_indices(
            _Names(ref), record if record is not None else ref.meta.get("record") or None  # type: ignore[arg-type]
        )
        rec_every = max(1, min(int(record_every), n_steps + 1))
        n_rows = n_steps // rec_every
        need = (n_rows + 1) * (len(rec_idx) * K + 1) * 8
        if need > fileio.limit("record_bytes"):
            raise SNSError.at(
                None,
                f"recording {len(rec_idx)} neurons of {K} variants for {n_rows + 1:,} samples needs "
                f"{fileio.human_bytes(need)}, more than the limit of "
                f"{fileio.human_bytes(fileio.limit('record_bytes'))}",
                "fewer variants per batch, fewer recorded neurons or a larger record interval "
                "(or raise SNS_MAX_RECORD_BYTES)",
            )
        stims = [
            list(self.nets[k].meta.get("stimuli", []))
            if stimuli is None or stimuli[k] is None
            else list(stimuli[k])
            for k in range(K)
        ]
        start_V, start_h, start_m, start_steps = self._V.copy(), self.h.copy(), self.m.copy(), self.steps
        channels = ref.input_names
        n_ch = len(channels)
        out = np.empty((K, n_rows + 1, len(rec_idx)))
        out[:, 0] = self._V[rec_idx].T
        any_stim = n_ch > 0 and any(stims)
        ch_ptr = ref.ch_ptr if any_stim else self._no_ptr
        caches: list[dict[str, Any]] = [{} for _ in range(K)]
        rows, done, phase = 1, 0, 0
        complete = True
        try:
            while done < n_steps:
                n = min(chunk_steps, n_steps - done)
                ch = np.zeros((n, n_ch, K)) if any_stim else self._no_ch
                if any_stim:
                    t_steps = (self.steps + np.arange(n)) * self.dt
                    for k in range(K):
                        if stims[k]:
                            ch[:, :, k] = channel_currents(stims[k], channels, t_steps, caches[k])
                got = self._step(n, StepInputs(ch, ch_ptr, ref.ch_idx, rec_idx, out), rec_every, rows, phase)
                phase = (phase + n) % rec_every
                rows += got
                done += n
                self.steps += n
                self.t = self.steps * self.dt
        except KeyboardInterrupt:
            complete = False
        t = self.t_of_rows(start_steps, rows, rec_every)
        recs = []
        names = [ref.names[i] for i in rec_idx]
        finite = (
            np.isfinite(self._V).all(axis=0)
            & np.isfinite(self.h).all(axis=0)
            & np.isfinite(self.m).all(axis=0)
        )
        # each variant's times, E_r and R: rows of one array each (made in one copy, not K)
        ts = np.repeat(t[None], K, axis=0)
        E_rs, Rs = (
            np.repeat(getattr(ref, f)[rec_idx][None], K, axis=0)
            if all(getattr(n, f) is getattr(ref, f) for n in self.nets)
            else np.array([getattr(n, f)[rec_idx] for n in self.nets], dtype=np.float64)
            for f in ("E_r", "R")
        )
        finite_k = finite.tolist()
        for k in range(K):
            net = self.nets[k]
            if complete and not finite_k[k]:
                sim = Simulator(net, self.dt)
                sim.set_state(V=start_V[:, k], h=start_h[:, k])
                if hasattr(sim, "m"):
                    sim.set_state(m=start_m[:, k])
                sim.steps, sim.t = start_steps, start_steps * self.dt
                recs.append(
                    sim.run(
                        duration,
                        record=[_escape(n) for n in names],
                        stimuli=stims[k],
                        record_every=record_every,
                        chunk_steps=chunk_steps,
                    )
                )
                continue
            meta = {"E_r": E_rs[k], "R": Rs[k], "dt": np.array(self.dt), "record_every": np.array(rec_every)}
            recs.append(Recording(ts[k], list(names), out[k, :rows], meta, complete, ""))
        return recs

    def t_of_rows(self, start_steps: int, rows: int, rec_every: int) -> np.ndarray:
        """Times (ms) of ``rows`` recorded rows of a run that started at step ``start_steps``."""
        t0 = start_steps * self.dt
        t = np.empty(rows)
        t[0] = t0
        t[1:] = t0 + np.arange(1, rows) * rec_every * self.dt
        return t


def _initial_gates(net: CompiledNetwork) -> tuple[np.ndarray, np.ndarray]:
    """(h, m) at t = 0 as :meth:`Simulator.reset` sets them (the same calls on the same arrays,
    so the same bits): the file's h0, m0 where given, else h∞(V0), m∞(V0)."""
    try:
        from .gates import h_inf, m_inf
    except ImportError:  # a kernel without the m-gate: h as the simulator sets it, m unused
        sim = Simulator(net)
        return sim.h.copy(), np.zeros_like(sim.h)
    p = net.nap_par
    V0 = net.V0[net.nap_idx]
    h = h_inf(p, V0)
    m = m_inf(p, V0)
    for given, gate in ((getattr(net, "nap_h0", None), h), (getattr(net, "nap_m0", None), m)):
        if given is not None and len(given) == len(gate):
            set_ = ~np.isnan(given)
            gate[set_] = given[set_]
    return h, m


def _initial_gates_all(
    nets: list[CompiledNetwork], nap_par: np.ndarray, V0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(h, m), each (n_nap, K), at t = 0 for all variants: the steady states at V0 in one
    element-wise evaluation (the same expressions as :meth:`Simulator.reset`, so the same
    values), then each variant's file-given h0, m0."""
    try:
        from .gates import h_inf, m_inf
    except ImportError:
        pairs = [_initial_gates(n) for n in nets]
        return np.stack([p[0] for p in pairs], axis=-1), np.stack([p[1] for p in pairs], axis=-1)
    V = V0[nets[0].nap_idx]
    h = h_inf(nap_par, V)
    m = m_inf(nap_par, V)
    for attr, gate in (("nap_h0", h), ("nap_m0", m)):
        # variants of one compiled network share their arrays: each distinct one is read once
        first = getattr(nets[0], attr, None)
        by_id: dict[int, tuple[np.ndarray, list[int]]] = {}
        if all(getattr(net, attr, None) is first for net in nets):
            if first is not None and len(first) == gate.shape[0]:
                by_id[id(first)] = (first, list(range(len(nets))))
        else:
            for k, net in enumerate(nets):
                given = getattr(net, attr, None)
                if given is not None and len(given) == gate.shape[0]:
                    by_id.setdefault(id(given), (given, []))[1].append(k)
        for given, ks in by_id.values():
            set_ = ~np.isnan(given)
            if set_.any():
                gate[np.ix_(set_, ks)] = np.asarray(given)[set_][:, None]
    return h, m


class _Names(NamedTuple):
    """What :meth:`Simulator.record_indices` reads of a simulator: its network."""

    net: CompiledNetwork


def _escape(name: str) -> str:
    import glob

    return glob.escape(name)
