"""numba kernels: exponential-Euler stepping of non-spiking SNS neurons with graded synapses.

Membrane (all neurons updated from the previous step's state, conductances held over the step):

    G_tot = G_m + Σ g·a + g_Na,    I_tot = G_m·E_r + Σ g·a·E_syn + g_Na·E_Na + I_bias + I_ext
    V∞ = I_tot / G_tot,            V ← V∞ + (V − V∞)·exp(−G_tot·dt / C)

which is exact for conductances constant over the step (as AnimatLab computes it) and
unconditionally stable. Each neuron's decay factor exp(−G·dt/C) is cached and recomputed only
when G changes (exact; and forgotten when dt or, in place, C changes). Synaptic activation
a = clip((V_pre − E_lo)/(E_hi − E_lo), 0, 1) is computed once per *activation class* (distinct
presynaptic neuron and thresholds), so each synapse streams only a class index and two numbers
(g and g·E_syn): 20 bytes.

NaP: g_Na = G_Na·m·h with both gates from the previous step, then the gates' update:
h ← h∞ + (h − h∞)·exp(−dt/τ_h(V)) and m ← m∞ + (m − m∞)·exp(−dt/τ_m), with τ_m either constant
(``tau_m``) or voltage-dependent of τ_h's form, τ_m(V) = τ_m,max·m∞·√(K_m·exp(S_m·(E_m − V)))
(``tau_m_max``, as AnimatLab integrates m); neither: m = m∞(V), instantaneous.
Units: mV, nA, µS, nF, ms.

The kernel takes its arrays in three named bundles (:class:`NetArrays`, :class:`StateArrays`,
:class:`StepInputs`): numba unboxes a namedtuple of arrays field by field, so the bundles cost
nothing per call and keep the argument list readable.

Layout for speed (:func:`net_arrays`): a network's rows are mostly of one or two synapses, and a
per-row loop of varying length mispredicts its branches on every neuron. The first synapse of
every row is therefore summed in a pass of its own (an empty row points to a class whose
activation is always 0), rows of two or three synapses add their others in a second pass, in two
slots without a branch (a row of two has class n_cls, activation 0, and weights -0.0 in its
third: adding -0.0 leaves any sum as it was, -0.0 and NaN included), and rows of four or more are
summed as before, with four partial sums; the sums are the same, in the same order, as one loop
per row would form, so the results are bit-identical to it. Rows of more
than SEGMENT_ROW synapses (large random networks) are summed per reversal potential from a copy
of their weights (12 bytes a synapse instead of 20; equal to 1e-12 mV): that copy is made with
the layout, so a Simulator must be told (:meth:`~sns_compiler.simulator.Simulator.reload_arrays`)
when such weights are changed in place; every other value is read from the network's arrays at
each step.

Event-driven steps (every network without rows summed per reversal potential, i.e. all but
large random ones; the passes below are the others'): a walking-sized network changes little
from step to step (benchmarks/networks/walking_size.yaml at rest under random I_ext: of 1,098
neurons ≈170 change V per step, of 870 classes ≈50 change activation), and most of the dense
passes recompute what is bit for bit what they computed the step before. So each step
recomputes only (1) the activations of the classes of neurons whose V moved in the last step,
listing the rows of those whose activation changed; (2) the NaP neurons, but for those whose V
and gates repeat bit for bit (h and m at rest at an unchanged V stay so, and so does g_Na);
(3) for the listed rows and NaP neurons and the input channels' targets, the row sums (rows of
up to three synapses in three slots, the slots past the row's end of class n_cls, activation 0,
adding 0 to the sums; longer rows as the long-row pass sums them), G, I_tot and V∞, and exp only
where G changed; (4) V of the listed neurons and of those that moved in the last step. A neuron
outside these lists has V∞ and decay factor as they were, and V at rest under them: its next V
is its V. Each neuron is listed once (``mark`` holds the step of its listing). The caches are
carried from call to call (the closed loop calls 5 steps at a time) when the state and the
network bundle are the pair they were at the last call (ids in ``ev_snap`` and ``iwork``),
dt and C are as they were, and every other parameter (nrn, cls_par, syn_w, nap_par, read in
place) equals the bundle's copy of it (compared at each call, ≈10k values for walking_size,
unless the simulator promised they are not changed in place: ``Simulator.trust_arrays``, which
``run_closed_loop`` gives for its run; they are then compared once, at the first event-driven
call after the promise, ``cache_dt[1]`` going 1 -> 2);
V, I_ext, h and m set from outside are found by comparing them with their copies at the end of
the last call: a V set moves, an I_ext changed lists its row, gates set are taken up; anything
else makes the first step of the call recompute every class, row and neuron. The sums are
formed as the dense passes form them: results bit-identical to them (and to the baseline kernel,
tests/test_kernel_baseline.py, also across calls with every kind of change between them).

exp is inlined (:func:`_exp`, glibc's algorithm as its FMA build computes it): bit-identical to
libm's exp here, and the kernel's ≈240 exps per step of walking_size no longer cost a call each.

The event-driven steps pay where few neurons move; where most do (a network never at rest, e.g.
I_ext changed at every call) they cost more than the dense passes (walking_size: ≈26 against
≈16 µs per step; in the closed loop, ≈380 of its 1,098 neurons moving, ≈17 against ≈10.5). So a
call that ends with more than a quarter of the neurons moving (BUSY_SHARE; the costs cross near
230 of walking_size's, where the event-driven steps cost ≈8 µs at ≈170 moving) hands the next
BUSY_CALLS calls to the dense passes (their caches are the same rows; the event-driven
steps take over again with a step that recomputes everything).

Measured (AMD EPYC, 2 shared cores; best CPU time of interleaved repeats, µs per step of
walking_size, before -> after): at rest under constant random I_ext (benchmarks/neuron_step.py)
5 steps per call 10.5 -> ≈5.2 (of which ≈1.3 per step are the call: Simulator.advance ≈1.4 µs,
unboxing the bundles ≈1.8 µs, the parameter comparison ≈2.5 µs; with the parameters trusted,
as the closed loop runs, ≈5.2: the comparison is gone, 2026-12-24), 1,000 per call 9.5 -> ≈3.7;
with I_ext changed at every call (the dense passes, with the inlined exp) 17 -> ≈15. The closed
loop's I_ext replayed (benchmarks/neuron_step.py, last line; ≈380 neurons moving per step): ≈12
-> ≈10.7, 2026-12-24, by dense passes whose loops vectorise where LLVM can prove them safe (the
membrane's, the exp of the changed neurons; the loops that gather, act[cls] or V[pre], stay
scalar: LLVM cannot bound a gathered array to check it against the stored one), the short rows
in slots without a branch, √ as an instruction (_sqrt) and busy calls from a quarter moving.

Column-blocked layout of those rows (:func:`class_blocks`, :func:`_blocks`): the activations of
a large random network (8 bytes a class: 800 KB for 1e5 classes) outgrow a core's caches (here 32
KB L1, 512 KB L2), and its long rows' random gathers wait on L3. Above ONE_BLOCK_CLASSES classes
(4096) they are cut into the fewest equal blocks, at least two, of at most BLOCK_CLASSES (16384,
128 KB), and the per-reversal segments are summed block by block: for each block, every segment's
synapses in it, each segment's sum carried over the blocks in a scratch array (``seg_acc``, n_seg
values, streamed once per block). One segment has only a few synapses in one block, and as many
short loops would mispredict their ends, so each block's pieces are sorted by length and laid
LANES (8) side by side in *slices*, padded to their longest piece (class n_cls, whose activation
is always 0, and g = 0; 0.01 % more entries in benchmarks/kernel.py's network): one loop per
slice, eight independent sums. Still 12 bytes a synapse; the block count depends only on the
class count (deterministic), the sums equal the one-block layout's to 1e-12 mV (the same
additions in another order). Positions and classes in every synapse loop are unsigned: numba
fixes up negative indices of a signed type at every access, which cost a third of the loop. 1e7
synapses over 1e5 neurons (7 blocks): 0.35 -> 0.7-0.8 Gsyn/s (benchmarks/kernel.py --blocked).
"""

from __future__ import annotations

import itertools
import types
from decimal import Decimal, localcontext
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, prange
from numba import types as nbt
from numba.core import cgutils
from numba.core import types as _nbtypes
from numba.experimental import structref as _structref
from numba.extending import intrinsic

# Row layout of the packed parameter arrays, declared once (with each field's dimension, default
# and bounds) in sns_compiler.fields. NAP_TAUM: constant m-gate time constant (ms), NAP_TAUMMAX:
# τ_m,max of the voltage-dependent one (ms); both 0: m instantaneous; NAP_ROWS: rows of the
# kernel's NaP parameter array.
from .fields import (
    NAP_E,
    NAP_EH,
    NAP_EM,
    NAP_G,
    NAP_KH,
    NAP_KM,
    NAP_ROWS,
    NAP_SH,
    NAP_SM,
    NAP_TAU,
    NAP_TAUM,
    NAP_TAUMMAX,
    NRN_C,
    NRN_GM,
    NRN_GMER,
    NRN_IBIAS,
)

# -- exp: glibc's algorithm (sysdeps/ieee754/dbl-64/e_exp.c, its FMA build that glibc selects on
# x86-64 CPUs with FMA), inlined: equal bit for bit to libm's exp on this machine (tested on 1.5e7
# arguments, random bit patterns among them, tests/test_kernel_analytic.py), without a call per
# exp (a call costs the kernel about as much again: its registers are saved around it). Arguments
# outside 2^-54 <= |x| < 512 (and NaN, inf) go to libm's exp itself.


def _exp_table() -> np.ndarray:
    """2^(k/128) = H_k·(1 + T_k): T_k's bits, then H_k's less k·2^45 (the table of e_exp_data.c)."""
    t = np.zeros(256, dtype=np.uint64)
    with localcontext() as ctx:
        ctx.prec = 60
        for k in range(128):
            ex = Decimal(2) ** (Decimal(k) / 128)
            H = float(ex)
            t[2 * k] = np.array(float((ex - Decimal(H)) / Decimal(H))).view(np.uint64)
            t[2 * k + 1] = (int(np.array(H).view(np.uint64)) - (k << 45)) % 2**64
    return t


_EXP_TAB = _exp_table()
_EXP_INVLN2N = float.fromhex("0x1.71547652b82fep0") * 128
_EXP_SHIFT = float.fromhex("0x1.8p52")
_EXP_NEGLN2HIN = float.fromhex("-0x1.62e42fefa0000p-8")
_EXP_NEGLN2LON = float.fromhex("-0x1.cf79abc9e3b3ap-47")
_EXP_C2 = float.fromhex("0x1.ffffffffffdbdp-2")
_EXP_C3 = float.fromhex("0x1.555555555543cp-3")
_EXP_C4 = float.fromhex("0x1.55555cf172b91p-5")
_EXP_C5 = float.fromhex("0x1.1111167a4d017p-7")


@intrinsic
def _fma(typingctx, a, b, c):  # pragma: no cover - compiled
    """a·b + c rounded once (llvm.fma)."""
    def codegen(context, builder, sig, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d, d]), "llvm.fma.f64")
        return builder.call(fn, args)

    return nbt.float64(nbt.float64, nbt.float64, nbt.float64), codegen


@intrinsic
def _bits(typingctx, x):  # pragma: no cover - compiled
    """The bits of a float64."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return nbt.uint64(nbt.float64), codegen


@intrinsic
def _double(typingctx, u):  # pragma: no cover - compiled
    """The float64 of 64 bits."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return nbt.float64(nbt.uint64), codegen


@intrinsic
def _div(typingctx, a, b):  # pragma: no cover - compiled
    """a / b without the check for b = 0 that numba's Python error model adds to each division
    (which keeps a loop of them from vectorising): the caller checks b for 0 itself."""
    def codegen(context, builder, sig, args):
        return builder.fdiv(args[0], args[1])

    return nbt.float64(nbt.float64, nbt.float64), codegen


@intrinsic
def _sqrt(typingctx, x):  # pragma: no cover - compiled
    """√x (llvm.sqrt: the correctly rounded square root, as libm's; NaN below 0), an instruction
    instead of numba's call of libm's sqrt (a call in a loop keeps it from vectorising and has
    the registers saved around it)."""
    def codegen(context, builder, sig, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d]), "llvm.sqrt.f64")
        return builder.call(fn, args)

    return nbt.float64(nbt.float64), codegen


@njit(inline="always")
def _exp_odd(x):  # pragma: no cover - compiled
    """Whether ``x`` is outside the range of :func:`_exp_core` (2^-54 <= |x| < 512; NaN, inf)."""
    b = _bits(x)
    return ((b >> np.uint64(52)) & np.uint64(0x7FF)) - np.uint64(0x3C9) > np.uint64(0x3E)


@njit(inline="always")
def _exp_core(x):  # pragma: no cover - compiled
    """exp(x) for 2^-54 <= |x| < 512 as libm computes it (see above); without a branch, so a
    loop of it vectorises (elsewhere it gives a wrong value, no fault)."""
    kr = _fma(x, _EXP_INVLN2N, _EXP_SHIFT)
    ki = _bits(kr)
    kd = kr - _EXP_SHIFT
    r = _fma(kd, _EXP_NEGLN2LON, _fma(kd, _EXP_NEGLN2HIN, x))
    j = (ki & np.uint64(127)) * np.uint64(2)
    tail = _double(_EXP_TAB[j])
    scale = _double(_EXP_TAB[j + np.uint64(1)] + (ki << np.uint64(45)))
    r2 = r * r
    t1 = _fma(_fma(r, _EXP_C3, _EXP_C2), r2, r + tail)
    tmp = _fma(r2 * r2, _fma(r, _EXP_C5, _EXP_C4), t1)
    return _fma(scale, tmp, scale)


@njit(inline="always")
def _exp(x):  # pragma: no cover - compiled
    """exp(x), as libm computes it (see above)."""
    if _exp_odd(x):
        return np.exp(x)
    return _exp_core(x)


#: calls that take the dense passes after an event-driven call that ended with more than
#: 1/BUSY_SHARE of the neurons moving (then the event-driven steps cost more than the dense ones)
BUSY_CALLS = 50
BUSY_SHARE = 4
#: rows of the float scratch array (see :func:`work_array`)
WORK_ROWS = 17
#: rows of at most this many synapses are summed in the short-row passes
SHORT_ROW = 3
#: rows of more than this many synapses are summed per reversal potential (12 bytes a synapse)
SEGMENT_ROW = 16
#: networks of at most this many activation classes keep one block (their activations, 8 bytes
#: a class, fit the 32 KB L1 data cache of one core)
ONE_BLOCK_CLASSES = 4096
#: above that, the classes are cut into two or more blocks of at most this many (128 KB of
#: activations, a quarter of one core's 512 KB L2 cache)
BLOCK_CLASSES = 16384
#: segments summed side by side in one slice of the column-blocked layout
LANES = 8


_NO_PTR = np.zeros(1, dtype=np.uint64)
_NO_SNAP = np.zeros(2)
#: ids of the network bundles and states, pairing a state's caches with one network's
_IDS = itertools.count(1)
_NO_IDX = np.zeros(0, dtype=np.uint32)
_NO_SLOTS = np.zeros((2, 0), dtype=np.uint32)
_NO_SLOTS_U64 = np.zeros((2, 0), dtype=np.uint64)
_NO_SLOT_W = np.zeros((4, 0))


class NetArrays(NamedTuple):
    """The network's constant arrays as the kernel reads them (see :func:`net_arrays`)."""

    nrn: np.ndarray  # (4, N): C (nF), G_m (µS), G_m·E_r (nA), I_bias (nA)
    cls_pre: np.ndarray  # int32[n_cls]: presynaptic neuron of each activation class
    cls_par: np.ndarray  # (2, n_cls): E_lo (mV), 1/(E_hi − E_lo) (1/mV)
    indptr: np.ndarray  # uint64[N+1]: CSR row pointers (synapses by postsynaptic neuron; a view)
    syn_cls: np.ndarray  # uint32[S]: activation class of each synapse (a view of the int32)
    syn_w: np.ndarray  # (2, S): g_max (µS), g_max·E_syn (nA)
    nap_idx: np.ndarray  # int64[n_nap]: neurons with a persistent sodium channel
    nap_par: np.ndarray  # (NAP_ROWS, n_nap): G, E_Na, S_m, E_m, K_m, S_h, E_h, K_h, τ_h,max, τ_m
    first_cls: np.ndarray  # uint32[N]: class of each row's first synapse (n_cls if the row is empty)
    first_syn: np.ndarray  # int64[N]: that synapse's index into syn_w (0 for an empty row)
    first_w: np.ndarray  # (2, N): its g_max and g_max·E_syn, copied from syn_w at each call
    short_rows: np.ndarray  # int64: rows of 2..SHORT_ROW synapses
    long_rows: np.ndarray  # int64: rows of more than SHORT_ROW synapses, summed synapse by synapse
    seg_rows: np.ndarray  # int64: rows of more than SEGMENT_ROW synapses, summed per reversal
    row_seg: np.ndarray  # int64[len(seg_rows)+1]: each such row's segments in seg_ptr
    seg_ptr: np.ndarray  # uint64[n_seg+1]: each segment's synapses in seg_cls, seg_g
    seg_E: np.ndarray  # float64[n_seg]: the reversal potential (mV) shared by a segment
    seg_cls: np.ndarray  # uint32: activation class of each segment synapse (empty if blocked)
    seg_g: np.ndarray  # float64: g_max (µS) of each segment synapse (empty if blocked)
    blk_sl: np.ndarray  # int64[n_blk+1]: each class block's slices (one entry: not blocked)
    blk_ptr: np.ndarray  # uint64[n_sl+1]: each slice's entries in blk_cls, blk_g (LANES a column)
    blk_seg: np.ndarray  # int64[LANES·n_sl]: segment of each lane (n_seg: a padding lane)
    blk_cls: np.ndarray  # uint32: activation class of each entry (n_cls, always 0, for padding)
    blk_g: np.ndarray  # float64: g_max (µS) of each entry (0 for padding)
    seg_acc: np.ndarray  # float64[n_seg+1] scratch: Σ g·a (µS) of each segment over the blocks
    # the event-driven steps' (see _steps); defaults for bundles that the batched kernel makes
    ev_snap: np.ndarray = _NO_SNAP  # float64: G_m, G_m·E_r, I_bias, cls_par, syn_w, nap_par as the
    #                                 last call saw them (NaN: none), this bundle's id, the state's
    ev_u64: np.ndarray = _NO_PTR  # uint64: pre_ptr[N+1] (each neuron's classes in pre_cls),
    #                               post_ptr[n_cls+1] (each class's rows in post_idx), row_syn[3·N]
    #                               (synapses of rows of <= 3, the row's first past its end)
    ev_u32: np.ndarray = _NO_IDX  # uint32: pre_cls[n_cls] (the classes by presynaptic neuron),
    #                               row_cls[3·N] (classes of those rows' synapses, n_cls past the
    #                               end), post_idx (the rows of each class, each once)
    # the dense passes' short rows (short_rows[r] of 2..SHORT_ROW = 3 synapses), their second and
    # third synapses in two slots (a row of two: class n_cls, activation 0, and weights -0.0 in the
    # third, adding -0.0, which leaves any sum as it was)
    short_cls: np.ndarray = _NO_SLOTS  # uint32 (2, n_short): class of slots 1, 2 (n_cls: none)
    short_syn: np.ndarray = _NO_SLOTS_U64  # uint64 (2, n_short): their synapses (0: none)
    short_w: np.ndarray = _NO_SLOT_W  # (4, n_short): g (slots 1, 2), g·E_syn (slots 1, 2), copied
    #                                   from syn_w at each call (-0.0: none)
    # 1 where first_w and short_w were copied at a call under the state's trust
    # (Simulator.trust_arrays) and every call since was trusted: then they are not copied again
    copy_ok: np.ndarray = _NO_SNAP  # float64[1]


class StateArrays(NamedTuple):
    """What the kernel updates in place."""

    V: np.ndarray  # (N,) membrane potentials (mV)
    h: np.ndarray  # (n_nap,) NaP inactivation
    m: np.ndarray  # (n_nap,) NaP activation (= m∞(V) where τ_m = 0)
    I_ext: np.ndarray  # (N,) external current (nA), read only
    work: np.ndarray  # (WORK_ROWS, N + n_cls + 1) float scratch, from work_array
    iwork: np.ndarray  # int64[5·N + 10] scratch, from iwork_array
    cache_dt: np.ndarray  # (2,) the step (ms) the cached decay factors were made for; the
    # parameters' trust (Simulator.trust_arrays): 0 compared at every call, 1 to be compared once
    # more, 2 trusted unchanged (a (1,) array: always compared)


class StepInputs(NamedTuple):
    """Input-channel currents and the recording target of one kernel call."""

    ch_vals: np.ndarray  # (steps, n_ch): current (nA) of channel c during step k
    ch_ptr: np.ndarray  # int64[n_ch+1]: CSR pointers into ch_idx
    ch_idx: np.ndarray  # int64: target neurons of each channel
    rec_idx: np.ndarray  # int64[n_rec]: recorded neurons
    rec_out: np.ndarray  # (rows, n_rec): recorded V (mV), one row every rec_every steps


@njit(inline="always")
def _sync(x, snap, o, r0):  # pragma: no cover - compiled
    """Whether rows ``r0``… of the 2-d ``x`` differ from ``snap[o:]`` (NaN: always), which then
    takes their values."""
    rows, cols = x.shape
    d = 0
    for r in range(r0, rows):
        xr = x[r]
        y = snap[o + (r - r0) * cols : o + (r - r0 + 1) * cols]
        for i in range(cols):
            d |= xr[i] != y[i]  # (a branch-free form that vectorises)
    if d:
        for r in range(r0, rows):
            snap[o + (r - r0) * cols : o + (r - r0 + 1) * cols] = x[r]
    return d != 0


@njit(inline="always")
def _row_sums(s, end, act, syn_cls, syn_g, syn_gE):  # pragma: no cover - compiled
    """Σ g·a (µS) and Σ g·E·a (nA) of the synapses ``s``…``end`` (unsigned positions) of one row,
    with four independent partial sums, which break the floating-point add dependency chain (a
    fixed order: results are bit-identical from run to run). The long rows of the dense passes and
    of the event-driven steps are summed by this one function, so both add in the same order."""
    u1 = np.uint64(1)
    u2 = np.uint64(2)
    u3 = np.uint64(3)
    u4 = np.uint64(4)
    g0 = g1 = g2 = g3 = 0.0
    e0 = e1 = e2 = e3 = 0.0
    while s + u4 <= end:
        a0 = act[syn_cls[s]]
        a1 = act[syn_cls[s + u1]]
        a2 = act[syn_cls[s + u2]]
        a3 = act[syn_cls[s + u3]]
        g0 += syn_g[s] * a0
        g1 += syn_g[s + u1] * a1
        g2 += syn_g[s + u2] * a2
        g3 += syn_g[s + u3] * a3
        e0 += syn_gE[s] * a0
        e1 += syn_gE[s + u1] * a1
        e2 += syn_gE[s + u2] * a2
        e3 += syn_gE[s + u3] * a3
        s += u4
    while s < end:
        a0 = act[syn_cls[s]]
        g0 += syn_g[s] * a0
        e0 += syn_gE[s] * a0
        s += u1
    return (g0 + g1) + (g2 + g3), (e0 + e1) + (e2 + e3)


@njit(inline="always")
def _nap_step(q, Vi, dt, nap_par, hq, mq):  # pragma: no cover - compiled
    """One step of NaP neuron ``q`` at V = ``Vi`` (mV) from its gates ``hq``, ``mq``: (g_Na in
    µS from the gates before the step, h and m after it). m is m∞(V) where it has no time
    constant; τ_m(V) = τ_m,max·m∞·√z_m where it is voltage-dependent; a τ that underflowed to 0
    (V far below E_h, or E_m) makes the gate jump to its steady state."""
    zm = nap_par[NAP_KM, q] * _exp(nap_par[NAP_SM, q] * (nap_par[NAP_EM, q] - Vi))
    minf = 1.0 / (1.0 + zm)
    tau_m = nap_par[NAP_TAUM, q]
    tau_m_max = nap_par[NAP_TAUMMAX, q]
    m_used = mq if (tau_m > 0.0 or tau_m_max > 0.0) else minf
    g = nap_par[NAP_G, q] * m_used * hq
    z = nap_par[NAP_KH, q] * _exp(nap_par[NAP_SH, q] * (nap_par[NAP_EH, q] - Vi))
    hinf = 1.0 / (1.0 + z)
    tau = nap_par[NAP_TAU, q] * hinf * _sqrt(z)
    hn = hinf + (hq - hinf) * _exp(-dt / tau) if tau > 0.0 else hinf
    if tau_m_max > 0.0:
        tau_m = tau_m_max * minf * _sqrt(zm)
    mn = minf + (m_used - minf) * _exp(-dt / tau_m) if tau_m > 0.0 else minf
    return g, hn, mn


@njit(inline="always")
def _channel_currents(k, ch_vals, ch_ptr, ch_idx, I_ch):  # pragma: no cover - compiled
    """The input channels' currents of step ``k`` (nA) into ``I_ch`` at their targets (zeroed
    first; only the targets are touched, so ``I_ch`` stays 0 elsewhere); a neuron that is the
    target of several channels gets their sum, in channel order."""
    n_ch = ch_ptr.shape[0] - 1
    for j in range(ch_ptr[n_ch]):
        I_ch[ch_idx[j]] = 0.0
    for c in range(n_ch):
        v = ch_vals[k, c]
        for j in range(ch_ptr[c], ch_ptr[c + 1]):
            I_ch[ch_idx[j]] += v


@njit(inline="always")
def _list_once(lst, n, i, mark, stamp):  # pragma: no cover - compiled
    """Append ``i`` to the list ``lst[:n]`` unless it is listed at this ``stamp`` already (``mark``
    holds the stamp of each neuron's listing; written without a branch); the new length."""
    lst[n] = i
    n += mark[i] != stamp
    mark[i] = stamp
    return n


@njit(inline="always")
def _differs(x, y, n):  # pragma: no cover - compiled
    """Whether the first ``n`` values of ``x`` and ``y`` differ (NaN: always)."""
    d = 0
    for i in range(n):
        d |= x[i] != y[i]
    return d != 0


def _steps(n_steps: int, dt: float, net: NetArrays, st: StateArrays, inp: StepInputs,
           rec_every: int, rec_phase: int) -> int:
    """Advance ``n_steps`` of ``dt`` ms; returns the number of rows written to ``inp.rec_out``.

    ``rec_phase`` counts the steps since the last recorded row. Nothing is allocated: the
    scratch rows of ``st.work`` hold the conductance G of the cached decay factor (0; exact cache:
    the factor is reused only when G is bit-identical and ``dt`` and C the same as it was made
    with), channel currents (1), g_Na (2), g_Na·E_Na (3), synaptic activations (4, plus one
    always-zero class for empty rows), the decay factor (5), the synaptic conductance and current
    sums (6, 7; 6 then holds V∞) and this step's G (8) of the dense passes; V∞ (9), the V of each
    NaP neuron's last update (10) and whether its gates were at rest then (11) of the
    event-driven steps, with V, I_ext, h and m as the last call left them (12-15); the C of the
    decay cache (16). ``st.iwork`` holds the event-driven steps' marks (N), their lists (rows to
    sum, neurons moved last step and this one, changed G: N + 1 each) and five numbers: the
    state's id, the bundle it last ran with, the count of moved neurons, the step count, which
    list is the moved one.
    """
    n = st.V.shape[0]
    n_cls = net.cls_pre.shape[0]
    n_ch = inp.ch_ptr.shape[0] - 1
    n_nap = net.nap_idx.shape[0]
    n_rec = inp.rec_idx.shape[0]
    V = st.V
    h = st.h
    m = st.m
    I_ext = st.I_ext
    work = st.work
    changed = st.iwork
    G_prev = work[0]
    I_ch = work[1]
    gna = work[2]
    gnaE = work[3]
    act = work[4]
    decay = work[5]
    gsum = work[6]
    Isum = work[7]
    G_new = work[8]
    cls_pre = net.cls_pre
    cls_lo = net.cls_par[0]
    cls_inv = net.cls_par[1]
    indptr = net.indptr
    syn_cls = net.syn_cls
    syn_g = net.syn_w[0]
    syn_gE = net.syn_w[1]
    first_cls = net.first_cls
    first_syn = net.first_syn
    first_g = net.first_w[0]
    first_gE = net.first_w[1]
    short_rows = net.short_rows
    long_rows = net.long_rows
    seg_rows = net.seg_rows
    row_seg = net.row_seg
    seg_ptr = net.seg_ptr
    seg_E = net.seg_E
    seg_cls = net.seg_cls
    seg_g = net.seg_g
    blk_sl = net.blk_sl
    n_blk = blk_sl.shape[0] - 1
    blk_ptr = net.blk_ptr
    blk_seg = net.blk_seg
    blk_cls = net.blk_cls
    blk_g = net.blk_g
    seg_acc = net.seg_acc
    # unsigned positions and classes in the synapse loops: numba fixes up negative indices of a
    # signed type at every access, which cost a third of the long rows' time
    u1 = np.uint64(1)
    u2 = np.uint64(2)
    u3 = np.uint64(3)
    u4 = np.uint64(4)
    u5 = np.uint64(5)
    u6 = np.uint64(6)
    u7 = np.uint64(7)
    u8 = np.uint64(8)
    nap_idx = net.nap_idx
    nap_par = net.nap_par
    C = net.nrn[NRN_C]
    G_m = net.nrn[NRN_GM]
    GmEr = net.nrn[NRN_GMER]
    I_bias = net.nrn[NRN_IBIAS]
    ch_vals = inp.ch_vals
    ch_ptr = inp.ch_ptr
    ch_idx = inp.ch_idx
    act[n_cls] = 0.0  # the class of empty rows
    dt_same = st.cache_dt[0] == dt
    # parameters promised unchanged (Simulator.trust_arrays: cache_dt[1] = 2 once they have been
    # compared after the promise) are not compared again
    trusted = st.cache_dt.shape[0] > 1 and st.cache_dt[1] == 2.0
    if not trusted:
        net.copy_ok[0] = 0.0  # (the weights may change in place from now on)
    # the decay factors were made for another step, or for capacitances since changed in place:
    # forget them
    C_was = work[16]
    c_new = False if trusted else _differs(C, C_was, n)
    if not dt_same or c_new:
        G_prev[:] = np.nan
        st.cache_dt[0] = dt
        C_was[:n] = C
    rows = 0
    # no row summed per reversal potential: the event-driven steps, but for a while after a call
    # in which more than a quarter of the neurons moved at its end (then the dense passes are the
    # faster; the iwork of another kind of state, too short, takes the dense passes)
    busy = st.iwork.shape[0] < 5 * n + 10 or st.iwork[5 * n + 9] > 0
    if busy and st.iwork.shape[0] >= 5 * n + 10:
        st.iwork[5 * n + 9] -= 1
    if seg_rows.shape[0] == 0 and not busy:
        Vinf = work[9]
        nap_V = work[10]
        nap_still = work[11]
        ev_u64 = net.ev_u64
        ev_u32 = net.ev_u32
        pre_ptr = ev_u64[: n + 1]
        post_ptr = ev_u64[n + 1 : n + n_cls + 2]
        row_syn = ev_u64[n + n_cls + 2 :]
        pre_cls = ev_u32[:n_cls]
        row_cls = ev_u32[n_cls : n_cls + 3 * n]
        post_idx = ev_u32[n_cls + 3 * n :]
        V_was = work[12]
        I_was = work[13]
        h_was = work[14]
        m_was = work[15]
        iw = st.iwork
        meta = iw[5 * n + 4 :]  # this state's id, the network's last used, n_moved, step, parity
        mark = iw[:n]
        lists = iw[n : 5 * n + 4].view(np.uint64)
        chg = lists[3 * n + 3 : 4 * n + 4]
        todo = lists[: n + 1]
        if meta[4] == 0:
            moved = lists[n + 1 : 2 * n + 2]
            moved_new = lists[2 * n + 2 : 3 * n + 3]
        else:
            moved = lists[2 * n + 2 : 3 * n + 3]
            moved_new = lists[n + 1 : 2 * n + 2]
        snap = net.ev_snap
        n_snap = snap.shape[0] - 2  # then this bundle's id and that of the state it last ran
        if n_steps <= 0:
            meta[1] = 0  # (the step may have been changed, G_prev forgotten): recompute next time
            return 0
        # the steps go on from the last call's caches where they are still those of this network
        # and state: the same pair as last time, the step and C as they were, every other
        # parameter unchanged (compared with the bundle's copy of them); otherwise the first step
        # recomputes all
        full = meta[1] != snap[n_snap] or snap[n_snap + 1] != meta[0] or not dt_same or c_new
        if not trusted:
            full |= _sync(net.nrn, snap, 0, 1)  # (C: compared above)
            o = (net.nrn.shape[0] - 1) * n
            full |= _sync(net.cls_par, snap, o, 0)
            o += net.cls_par.size
            full |= _sync(net.syn_w, snap, o, 0)  # (float32 in a compact network)
            o += net.syn_w.size
            full |= _sync(nap_par, snap, o, 0)
            if st.cache_dt.shape[0] > 1 and st.cache_dt[1] == 1.0:
                st.cache_dt[1] = 2.0  # compared once since the promise: trusted from now on
        meta[1] = np.int64(snap[n_snap])
        snap[n_snap + 1] = meta[0]
        n_moved = meta[2]
        stamp = meta[3]
        nd0 = 0
        if not full:
            # what changed since the last call: V (set from outside) moves, I_ext makes its
            # neuron's V∞ be found again, gates set from outside are taken up
            stamp += 1
            if _differs(V, V_was, n):
                for j in range(n_moved):
                    mark[moved[j]] = stamp
                for i in range(n):
                    if not V[i] == V_was[i]:
                        n_moved = _list_once(moved, n_moved, i, mark, stamp)
            if _differs(I_ext, I_was, n):
                for i in range(n):
                    if not I_ext[i] == I_was[i]:
                        todo[nd0] = i
                        nd0 += 1
                        I_was[i] = I_ext[i]
            for q in range(n_nap):
                if h[q] != h_was[q] or m[q] != m_was[q]:
                    nap_still[q] = 0.0
        for k in range(n_steps):
            nd = 0
            stamp += 1
            if k == 0 and full:
                # the first step of a call recomputes everything from the network's arrays (values
                # changed in place, the state set, I_ext: all taken as at every step)
                for c in range(n_cls):
                    x = (V[cls_pre[c]] - cls_lo[c]) * cls_inv[c]
                    act[c] = min(max(x, 0.0), 1.0)
                for i in range(n):
                    todo[i] = i
                    mark[i] = stamp
                nd = n
                n_moved = 0
            else:
                if k == 0:
                    for j in range(nd0):
                        p = todo[j]
                        mark[p] = stamp
                    nd = nd0
                # only the classes of neurons whose V moved; the rows of a class whose activation
                # changed are to be summed again (each neuron listed once: mark holds the step)
                for j in range(n_moved):
                    i = moved[j]
                    Vi = V[i]
                    for t in range(pre_ptr[i], pre_ptr[i + u1]):
                        c = pre_cls[t]
                        x = (Vi - cls_lo[c]) * cls_inv[c]
                        a = min(max(x, 0.0), 1.0)
                        p0 = post_ptr[c]
                        p1 = post_ptr[c + u1]
                        if a == act[c]:
                            p1 = p0
                        act[c] = a
                        for t2 in range(p0, p1):
                            p = post_idx[t2]
                            nd = _list_once(todo, nd, p, mark, stamp)
            if n_ch > 0:
                _channel_currents(k, ch_vals, ch_ptr, ch_idx, I_ch)
                for j in range(ch_ptr[n_ch]):
                    p = ch_idx[j]
                    nd = _list_once(todo, nd, p, mark, stamp)
            for q in range(n_nap):
                i = nap_idx[q]
                Vi = V[i]
                # a gate pair at rest at an unchanged V stays as it is, and so does g_Na
                if not (k == 0 and full) and Vi == nap_V[q] and nap_still[q] != 0.0:
                    continue
                nap_V[q] = Vi
                hq = h[q]
                mq0 = m[q]
                g, hn, mn = _nap_step(q, Vi, dt, nap_par, hq, mq0)
                gna[i] = g
                gnaE[i] = g * nap_par[NAP_E, q]
                h[q] = hn
                nap_still[q] = 1.0 if (hn == hq and mn == mq0) else 0.0
                m[q] = mn
                nd = _list_once(todo, nd, i, mark, stamp)
            # the listed neurons: their rows summed as the passes below sum them, V∞, and the
            # list of those whose G changed
            nc = 0
            for j in range(nd):
                i = todo[j]
                s = indptr[i]
                end = indptr[i + u1]
                if end - s <= u3:
                    # three slots, those past the row's end of class n_cls (activation 0) on its
                    # first synapse: adding their g·0 = 0 leaves the sums as they were
                    r3 = u3 * np.uint64(i)
                    j0 = row_syn[r3]
                    j1 = row_syn[r3 + u1]
                    j2 = row_syn[r3 + u2]
                    a0 = act[row_cls[r3]]
                    a1 = act[row_cls[r3 + u1]]
                    a2 = act[row_cls[r3 + u2]]
                    gs = syn_g[j0] * a0
                    Is = syn_gE[j0] * a0
                    gs += syn_g[j1] * a1
                    Is += syn_gE[j1] * a1
                    gs += syn_g[j2] * a2
                    Is += syn_gE[j2] * a2
                else:
                    gs, Is = _row_sums(s, end, act, syn_cls, syn_g, syn_gE)
                G = G_m[i] + gs + gna[i]
                Itot = GmEr[i] + Is + gnaE[i] + ((I_ext[i] + I_bias[i]) + I_ch[i])
                Vinf[i] = Itot / G
                chg[nc] = i
                nc += G != G_prev[i]
                G_prev[i] = G
            # the decay factors of the neurons whose G changed, in a loop of their own (its
            # iterations overlap)
            for j in range(nc):
                i = chg[j]
                decay[i] = _exp(-G_prev[i] * dt / C[i])
            # V moves where V∞ or the decay may have changed and where it moved last step; a
            # neuron at rest at unchanged V∞ and decay stays where it is
            na = nd
            for j in range(n_moved):
                i = moved[j]
                na = _list_once(todo, na, i, mark, stamp)
            nm = 0
            for j in range(na):
                i = todo[j]
                Vo = V[i]
                vi = Vinf[i]
                Vn = vi + (Vo - vi) * decay[i]
                V[i] = Vn
                moved_new[nm] = i
                nm += Vn != Vo
            moved, moved_new = moved_new, moved
            meta[4] ^= 1
            n_moved = nm
            rec_phase += 1
            if n_rec > 0 and rec_phase >= rec_every:
                rec_phase = 0
                for r in range(n_rec):
                    inp.rec_out[rows, r] = V[inp.rec_idx[r]]
                rows += 1
        meta[2] = n_moved
        if BUSY_SHARE * n_moved > n:
            meta[5] = BUSY_CALLS
        meta[3] = stamp
        V_was[:n] = V
        if full:
            I_was[:n] = I_ext
        for q in range(n_nap):
            h_was[q] = h[q]
            m_was[q] = m[q]
        return rows
    if st.iwork.shape[0] >= 5 * n + 10:
        st.iwork[5 * n + 5] = 0  # these steps overwrite the event-driven steps' caches
    x_arg = work[9]  # (the event-driven steps' rows: recomputed after these steps)
    e_val = work[10]
    # each row's first synapse, contiguous for the steps of this call, taken from syn_w now (so
    # weights changed in place between calls are used), and the short rows' other two, -0.0
    # where a row has none; not again while the parameters stay trusted since the last copy
    short_cls = net.short_cls
    short_syn = net.short_syn
    short_w = net.short_w
    if not (trusted and net.copy_ok[0] == 1.0):
        if syn_g.shape[0] > 0:
            for i in range(n):
                j = first_syn[i]
                first_g[i] = syn_g[j]
                first_gE[i] = syn_gE[j]
        for q in range(2):
            for r in range(short_rows.shape[0]):
                j = short_syn[q, r]
                real = short_cls[q, r] != n_cls
                short_w[q, r] = syn_g[j] if real else -0.0
                short_w[2 + q, r] = syn_gE[j] if real else -0.0
        net.copy_ok[0] = 1.0 if trusted else 0.0
    sh_c1 = short_cls[0]
    sh_c2 = short_cls[1]
    sh_g1 = short_w[0]
    sh_g2 = short_w[1]
    sh_e1 = short_w[2]
    sh_e2 = short_w[3]
    cls_pre_u = cls_pre.view(np.uint32)
    for k in range(n_steps):
        # activations of the synapse classes, from the previous state
        for c in prange(n_cls):
            x = (V[cls_pre_u[c]] - cls_lo[c]) * cls_inv[c]
            act[c] = min(max(x, 0.0), 1.0)  # no branch; NaN stays NaN
        # input-channel currents (only their targets are touched; work[1] is zero elsewhere)
        if n_ch > 0:
            _channel_currents(k, ch_vals, ch_ptr, ch_idx, I_ch)
        # persistent sodium, all from the previous state: g_Na = G·m·h, then the gates' update
        for q in prange(n_nap):
            i = nap_idx[q]
            g, hn, mn = _nap_step(q, V[i], dt, nap_par, h[q], m[q])
            gna[i] = g
            gnaE[i] = g * nap_par[NAP_E, q]
            h[q] = hn
            m[q] = mn
        # synaptic sums: every row's first synapse (no branch), then the short rows' others in
        # order, then the long rows with four partial sums (as a per-row loop would add them)
        for i in prange(n):
            a0 = act[first_cls[i]]  # 0 for an empty row
            gsum[i] = first_g[i] * a0
            Isum[i] = first_gE[i] * a0
        for r in prange(short_rows.shape[0]):
            # two slots, without a branch (a missing third synapse adds -0.0·0)
            i = short_rows[r]
            a1 = act[sh_c1[r]]
            a2 = act[sh_c2[r]]
            gsum[i] = (gsum[i] + sh_g1[r] * a1) + sh_g2[r] * a2
            Isum[i] = (Isum[i] + sh_e1[r] * a1) + sh_e2[r] * a2
        for r in prange(long_rows.shape[0]):
            i = long_rows[r]
            s = indptr[i]
            end = indptr[i + 1]
            gsum[i], Isum[i] = _row_sums(s, end, act, syn_cls, syn_g, syn_gE)
        # rows of many synapses: Σ g·a·E_syn = Σ_seg E_seg·Σ g·a over runs of one reversal
        # potential, so a synapse streams a class and g (12 bytes, not 20): memory traffic and
        # the gathers' cache misses bound a large network's step
        if n_blk > 0:
            # column-blocked: the segments' synapses of one class block at a time (its
            # activations stay in the L2 cache), LANES segments of equal length side by side
            # per slice; each segment's sum carried over the blocks in seg_acc
            for sg in prange(seg_acc.shape[0]):
                seg_acc[sg] = 0.0
            for b in range(n_blk):
                # the lanes of one block's slices are distinct segments: no two threads add to
                # one sum
                for q in prange(blk_sl[b], blk_sl[b + 1]):
                    s = blk_ptr[q]
                    end = blk_ptr[q + 1]
                    g0 = g1 = g2 = g3 = g4 = g5 = g6 = g7 = 0.0
                    while s < end:
                        g0 += blk_g[s] * act[blk_cls[s]]
                        g1 += blk_g[s + u1] * act[blk_cls[s + u1]]
                        g2 += blk_g[s + u2] * act[blk_cls[s + u2]]
                        g3 += blk_g[s + u3] * act[blk_cls[s + u3]]
                        g4 += blk_g[s + u4] * act[blk_cls[s + u4]]
                        g5 += blk_g[s + u5] * act[blk_cls[s + u5]]
                        g6 += blk_g[s + u6] * act[blk_cls[s + u6]]
                        g7 += blk_g[s + u7] * act[blk_cls[s + u7]]
                        s += u8
                    ln = LANES * q
                    seg_acc[blk_seg[ln]] += g0
                    seg_acc[blk_seg[ln + 1]] += g1
                    seg_acc[blk_seg[ln + 2]] += g2
                    seg_acc[blk_seg[ln + 3]] += g3
                    seg_acc[blk_seg[ln + 4]] += g4
                    seg_acc[blk_seg[ln + 5]] += g5
                    seg_acc[blk_seg[ln + 6]] += g6
                    seg_acc[blk_seg[ln + 7]] += g7
            for r in prange(seg_rows.shape[0]):
                i = seg_rows[r]
                gs = 0.0
                Is = 0.0
                for sg in range(row_seg[r], row_seg[r + 1]):
                    gseg = seg_acc[sg]
                    gs += gseg
                    Is += gseg * seg_E[sg]
                gsum[i] = gs
                Isum[i] = Is
        else:
            for r in prange(seg_rows.shape[0]):
                i = seg_rows[r]
                gs = 0.0
                Is = 0.0
                for sg in range(row_seg[r], row_seg[r + 1]):
                    s = seg_ptr[sg]
                    end = seg_ptr[sg + 1]
                    g0 = g1 = g2 = g3 = 0.0
                    while s + u4 <= end:
                        g0 += seg_g[s] * act[seg_cls[s]]
                        g1 += seg_g[s + u1] * act[seg_cls[s + u1]]
                        g2 += seg_g[s + u2] * act[seg_cls[s + u2]]
                        g3 += seg_g[s + u3] * act[seg_cls[s + u3]]
                        s += u4
                    while s < end:
                        g0 += seg_g[s] * act[seg_cls[s]]
                        s += u1
                    gseg = (g0 + g1) + (g2 + g3)
                    gs += gseg
                    Is += gseg * seg_E[sg]
                gsum[i] = gs
                Isum[i] = Is
        # membrane: V∞ and the total conductance of every neuron (no branch)
        # in three loops of few arrays each, which vectorise (LLVM checks every pair of the
        # arrays a loop writes and reads for overlap, up to 8 pairs)
        for i in prange(n):
            G_new[i] = G_m[i] + gsum[i] + gna[i]
        for i in prange(n):
            Isum[i] = GmEr[i] + Isum[i] + gnaE[i] + ((I_ext[i] + I_bias[i]) + I_ch[i])
        n_zero = 0
        for i in prange(n):
            G = G_new[i]
            n_zero += G == 0.0
            gsum[i] = _div(Isum[i], G)  # V∞, in place of the sum it was made from
        if n_zero:
            raise ZeroDivisionError("division by zero")
        # the decay factor exp(−G·dt/C) only changes with G: most neurons sit below their
        # synapses' thresholds or saturate them, so their G repeats; the changed ones are listed
        # without a branch and only they divide and call exp
        n_changed = 0
        for i in range(n):
            G = G_new[i]
            changed[n_changed] = i
            x_arg[n_changed] = G
            e_val[n_changed] = C[i]
            n_changed += G != G_prev[i]
        # their exps in a loop without a branch (it vectorises), over their arguments laid out
        # contiguously; arguments out of _exp_core's range are done again by libm's exp
        n_zero = 0
        for j in prange(n_changed):
            Cj = e_val[j]
            n_zero += Cj == 0.0
            x_arg[j] = _div(-x_arg[j] * dt, Cj)
        if n_zero:
            raise ZeroDivisionError("division by zero")
        odd = False
        for j in range(n_changed):
            x = x_arg[j]
            e_val[j] = _exp_core(x)
            odd |= _exp_odd(x)
        if odd:
            for j in range(n_changed):
                if _exp_odd(x_arg[j]):
                    e_val[j] = np.exp(x_arg[j])
        for j in prange(n_changed):
            i = changed[j]
            G_prev[i] = G_new[i]
            decay[i] = e_val[j]
        for i in prange(n):
            Vinf = gsum[i]
            V[i] = Vinf + (V[i] - Vinf) * decay[i]
        rec_phase += 1
        if n_rec > 0 and rec_phase >= rec_every:
            rec_phase = 0
            for r in range(n_rec):
                inp.rec_out[rows, r] = V[inp.rec_idx[r]]
            rows += 1
    return rows


run_steps = njit(cache=True, nogil=True)(_steps)
run_steps.__doc__ = _steps.__doc__


# ---- one boxed argument for the closed loop's calls ---------------------------------------------
# A closed loop calls the kernel for a few steps at a time (5 neural steps of 0.1 ms per 0.5 ms
# physics step). numba unboxes every array of the argument bundles at each call, about 40 ns an
# array; the kernel reads about 40 of them, so the unboxing alone cost ~1.7 µs a call, a third of
# the call's 5 steps on a walking-sized network. A KernelBox is a numba structref holding the
# network's arrays and the state (references to the same buffers, not copies): it unboxes as one
# pointer (~0.2 µs), and run_boxed hands its bundles and the call's inputs to run_steps unchanged,
# so the results are those of a direct call. The serial Simulator makes every call through it,
# so that the kernel is compiled (and cached on disk) once, inside run_boxed. run_boxed lives in
# this file on purpose: numba's cache of a function is invalidated by changes to the function's
# own file only, so a run_boxed defined elsewhere kept running an edited kernel's old code. A box
# is made once per simulator and again whenever a bundle is replaced (Simulator.reload_arrays):
# writing into the arrays is seen through it, replacing them is not.
@_structref.register
class _KernelBoxType(_nbtypes.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, _nbtypes.unliteral(t)) for name, t in fields)


class KernelBox(_structref.StructRefProxy):
    """The kernel's bundles ``NetArrays`` and ``StateArrays`` as one object (see above)."""


_structref.define_proxy(KernelBox, _KernelBoxType, ["net", "state"])


@njit(cache=True)
def make_box(net, state):  # pragma: no cover - compiled
    """A :class:`KernelBox` over the given bundles (their arrays are shared, not copied)."""
    return KernelBox(net, state)


@njit(cache=True, nogil=True)
def run_boxed(n_steps, dt, box, inputs, rec_every, phase):  # pragma: no cover - compiled
    """``run_steps(n_steps, dt, box.net, box.state, inputs, rec_every, phase)``."""
    return run_steps(n_steps, dt, box.net, box.state, inputs, rec_every, phase)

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


def compiled_entry(kernel, args: tuple):
    """The compiled function of ``kernel`` (a numba dispatcher already called with ``args``) for
    the types of ``args``, to be called without the dispatcher's per-call typing; the dispatcher
    itself if numba does not expose it."""
    import numba

    try:
        key = tuple(numba.typeof(a) for a in args)
        return kernel.overloads[key].entry_point
    except (AttributeError, KeyError, TypeError, ValueError):
        return kernel


#: compiled entry points by (kernel, argument fingerprint), shared by all simulators
_ENTRIES: dict[tuple, object] = {}


def _fingerprint(x) -> object:
    """What numba's type of ``x`` depends on, found cheaply: an array's dtype, dimensions,
    contiguity, writeability and alignment; a (named) tuple's class and fields; a structref's
    numba type (that of its fields); else the type."""
    if isinstance(x, np.ndarray):  # flags: C_CONTIGUOUS 0x1, F_CONTIGUOUS 0x2, ALIGNED 0x100, WRITEABLE 0x400
        return (x.dtype.str, x.ndim, x.flags.num & 0x503)
    if isinstance(x, tuple):
        return (type(x), *(_fingerprint(v) for v in x))
    nb_type = getattr(x, "_numba_type_", None)  # a structref (KernelBox): its fields' types
    return type(x) if nb_type is None else nb_type


def call_kernel(kernel, args: tuple, entries: dict, key: tuple):
    """``kernel(*args)`` through its compiled entry point: the caller's ``entries[key]`` (``key``
    from the argument types that vary between its calls), else the one of this process for the
    arguments' :func:`_fingerprint`, else the dispatcher's (compiling if need be), found once.
    numba's dispatcher types the bundles in Python at each call (≈16 µs on a 10-neuron network),
    and finding the entry point from their types takes ≈0.4 ms: a closed loop calling a few steps
    at a time, or a sweep making many short-lived simulators, would pay them every time."""
    entry = entries.get(key)
    if entry is None:
        fp = (kernel, _fingerprint(args))
        entry = _ENTRIES.get(fp)
        if entry is None:
            out = kernel(*args)
            entries[key] = _ENTRIES[fp] = compiled_entry(kernel, args)
            return out
        entries[key] = entry
    return entry(*args)


def work_array(n_neurons: int, n_classes: int) -> np.ndarray:
    """Float scratch space for :func:`run_steps`: zeroed (g_Na of non-NaP neurons and channel
    currents of non-targets stay 0) but for the decay cache, which starts empty (NaN)."""
    w = np.zeros((WORK_ROWS, max(n_neurons, n_classes + 1, 1)), dtype=np.float64)
    w[0] = np.nan  # no decay factor cached yet
    w[16] = np.nan  # nor the capacitances it was made with
    return w


def state_arrays(
    V: np.ndarray, h: np.ndarray, m: np.ndarray, I_ext: np.ndarray, n_classes: int
) -> StateArrays:
    """A :class:`StateArrays` over the given state vectors, with fresh scratch space."""
    n = V.shape[0]
    return StateArrays(
        V, h, m, I_ext, work_array(n, n_classes), iwork_array(n), np.array([np.nan, 0.0])
    )


def iwork_array(n_neurons: int) -> np.ndarray:
    """Integer scratch space for :func:`run_steps`, with an id of its own (no caches yet)."""
    iw = np.zeros(5 * n_neurons + 10, dtype=np.int64)
    iw[5 * n_neurons + 4] = next(_IDS)
    return iw


def nap_rows(nap_par: np.ndarray) -> np.ndarray:
    """The NaP parameters with NAP_ROWS rows (a network packed without τ_m gets τ_m = 0)."""
    if nap_par.shape[0] >= NAP_ROWS:
        return np.ascontiguousarray(nap_par[:NAP_ROWS], dtype=np.float64)
    out = np.zeros((NAP_ROWS, nap_par.shape[1]))
    out[: nap_par.shape[0]] = nap_par
    return out


def net_arrays(
    nrn: np.ndarray,
    cls_pre: np.ndarray,
    cls_par: np.ndarray,
    indptr: np.ndarray,
    syn_cls: np.ndarray,
    syn_w: np.ndarray,
    nap_idx: np.ndarray,
    nap_par: np.ndarray,
    block_classes: int | None = None,
) -> NetArrays:
    """The kernel's view of a compiled network: its arrays plus the row layout (first synapse
    of each row apart; short and long rows listed; the long rows' class blocks, of
    ``block_classes`` classes each, by default from :func:`class_blocks`), computed once."""
    n = nrn.shape[1]
    n_cls = cls_pre.shape[0]
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    counts = np.diff(indptr)
    has = counts > 0
    first = indptr[:-1][has]
    first_cls = np.full(n, n_cls, dtype=np.uint32)
    first_cls[has] = syn_cls[first]
    first_syn = np.zeros(n, dtype=np.int64)
    first_syn[has] = first
    first_w = np.zeros((2, n))  # filled by the kernel at each call
    short_rows = np.flatnonzero((counts >= 2) & (counts <= SHORT_ROW)).astype(np.int64)
    # their second and third synapses in two slots (the third of a row of two: none)
    short_syn = np.zeros((2, len(short_rows)), dtype=np.uint64)
    short_cls = np.full((2, len(short_rows)), n_cls, dtype=np.uint32)
    for q in range(2):
        real = counts[short_rows] > q + 1
        short_syn[q, real] = indptr[short_rows[real]] + q + 1
        short_cls[q, real] = np.asarray(syn_cls)[indptr[short_rows[real]] + q + 1]
    seg = _segments(indptr, syn_cls, syn_w)
    in_seg = np.zeros(n, dtype=bool)
    in_seg[seg[0]] = True
    long_rows = np.flatnonzero((counts > SHORT_ROW) & ~in_seg).astype(np.int64)
    size = class_blocks(n_cls) if block_classes is None else max(1, int(block_classes))
    if len(seg[3]) and size < n_cls:
        blocks = _blocks(seg[2], seg[4], seg[5], n_cls, size)
        seg = (*seg[:4], seg[4][:0], seg[5][:0])  # the blocked copy replaces them
    else:
        blocks = (np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.uint64), np.zeros(0, dtype=np.int64),
                  np.zeros(0, dtype=np.uint32), np.zeros(0), np.zeros(len(seg[3]) + 1))
    # the kernel reads positions and classes unsigned (views: the same memory, so a structure
    # changed in place is seen as before)
    syn_cls_u = np.ascontiguousarray(syn_cls, dtype=np.int32).view(np.uint32)
    # the event-driven steps' maps: classes by presynaptic neuron, rows by class
    pre_cls = np.argsort(cls_pre, kind="stable").astype(np.uint32)
    pre_ptr = np.searchsorted(cls_pre[pre_cls], np.arange(n + 1)).astype(np.uint64)
    row_of = np.repeat(np.arange(n, dtype=np.int64), counts)
    pairs = np.unique(np.asarray(syn_cls, dtype=np.int64) * max(n, 1) + row_of) if len(row_of) else row_of
    post_idx = (pairs % max(n, 1)).astype(np.uint32)
    post_ptr = np.searchsorted(pairs // max(n, 1), np.arange(n_cls + 1)).astype(np.uint64)
    snap = np.full(3 * n + 2 * n_cls + 2 * syn_w.shape[1] + NAP_ROWS * len(nap_idx) + 2, np.nan)
    snap[-2:] = (next(_IDS), 0)
    # rows of up to three synapses in three slots (the event-driven steps)
    slot = np.arange(3)
    row_syn = indptr[:-1, None] + np.minimum(slot, np.maximum(counts[:, None] - 1, 0))
    row_syn[counts == 0] = 0
    real = (slot < counts[:, None]) & (counts[:, None] <= SHORT_ROW)
    row_cls = np.full((n, 3), n_cls, dtype=np.uint32)
    row_cls[real] = np.asarray(syn_cls)[row_syn[real]]
    return NetArrays(
        nrn, cls_pre, cls_par, indptr.view(np.uint64), syn_cls_u, syn_w, nap_idx, nap_rows(nap_par),
        first_cls, first_syn, first_w, short_rows, long_rows, *seg, *blocks,
        snap, np.concatenate((pre_ptr, post_ptr, row_syn.ravel().astype(np.uint64))),
        np.concatenate((pre_cls, row_cls.ravel(), post_idx)),
        short_cls, short_syn, np.zeros((4, len(short_rows))), np.zeros(1),
    )


def class_blocks(n_cls: int) -> int:
    """Classes per block of the column-blocked layout for ``n_cls`` activation classes: all of
    them (one block: the per-segment loops) up to ONE_BLOCK_CLASSES, else the fewest blocks, at
    least two, of at most BLOCK_CLASSES, of equal size (the last one smaller by the rest)."""
    if n_cls <= ONE_BLOCK_CLASSES:
        return max(n_cls, 1)
    n_blk = max(2, -(-n_cls // BLOCK_CLASSES))
    return -(-n_cls // n_blk)


def _blocks(
    seg_ptr: np.ndarray, seg_cls: np.ndarray, seg_g: np.ndarray, n_cls: int, size: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The column-blocked layout of the segments (``seg_ptr`` into ``seg_cls``, ``seg_g``):
    classes [b·size, (b+1)·size) form block b; within a block, every segment's synapses that
    fall in it (a *run*, in the segments' order) take one lane, the runs ordered by decreasing
    length (ties: by segment) and dealt LANES at a time into slices, each padded to its longest
    run (class n_cls, g = 0); a slice stores its LANES·L entries column by column."""
    n_seg = len(seg_ptr) - 1
    n_blk = -(-n_cls // size)
    order, run_start, run_blk, run_seg, runs_in = _block_order(
        seg_ptr.astype(np.int64), seg_cls, size, n_blk
    )
    run_len = np.diff(np.append(run_start, len(order)))
    ro = np.lexsort((-run_len, run_blk))  # by block, longest first (stable: then by segment)
    first_run = np.concatenate(([0], np.cumsum(runs_in)[:-1]))
    rank = np.arange(len(ro)) - first_run[run_blk[ro]]
    sl_in = -(-runs_in // LANES)
    blk_sl = np.concatenate(([0], np.cumsum(sl_in))).astype(np.int64)
    sl = blk_sl[run_blk[ro]] + rank // LANES  # slice of each run (sorted order)
    lane = rank % LANES
    sl_len = np.zeros(blk_sl[-1], dtype=np.int64)
    sl_len[sl[lane == 0]] = run_len[ro][lane == 0]  # its first run is its longest
    blk_ptr = np.concatenate(([0], np.cumsum(LANES * sl_len))).astype(np.int64)
    blk_seg = np.full(LANES * blk_sl[-1], n_seg, dtype=np.int64)
    blk_seg[LANES * sl + lane] = run_seg[ro]
    run_pos = np.empty(len(ro), dtype=np.int64)  # each run's first entry: slice start + lane
    run_pos[ro] = blk_ptr[sl] + lane
    blk_cls = np.full(blk_ptr[-1], n_cls, dtype=np.uint32)
    blk_g = np.zeros(blk_ptr[-1])
    _fill_blocks(order, run_start, run_len, run_pos, seg_cls, seg_g, blk_cls, blk_g)
    return blk_sl, blk_ptr.astype(np.uint64), blk_seg, blk_cls, blk_g, np.zeros(n_seg + 1)


@njit(cache=True)
def _block_order(seg_ptr, seg_cls, size, n_blk):  # pragma: no cover - compiled
    """The segments' synapses by block (stable: by segment and order within one), as indices
    (``order``), and their runs: start in ``order``, block and segment of each, runs per block."""
    n_seg = seg_ptr.shape[0] - 1
    n_syn = seg_cls.shape[0]
    syn_in = np.zeros(n_blk + 1, dtype=np.int64)
    runs_in = np.zeros(n_blk, dtype=np.int64)
    last = np.full(n_blk, -1, dtype=np.int64)
    for sg in range(n_seg):
        for s in range(seg_ptr[sg], seg_ptr[sg + 1]):
            b = np.int64(seg_cls[s]) // size
            syn_in[b + 1] += 1
            if last[b] != sg:
                last[b] = sg
                runs_in[b] += 1
    syn_at = np.cumsum(syn_in)[:n_blk]
    run_at = np.zeros(n_blk, dtype=np.int64)
    for b in range(1, n_blk):
        run_at[b] = run_at[b - 1] + runs_in[b - 1]
    n_run = run_at[n_blk - 1] + runs_in[n_blk - 1] if n_blk else 0
    order = np.empty(n_syn, dtype=np.int64)
    run_start = np.empty(n_run, dtype=np.int64)
    run_blk = np.empty(n_run, dtype=np.int64)
    run_seg = np.empty(n_run, dtype=np.int64)
    last[:] = -1
    for sg in range(n_seg):
        for s in range(seg_ptr[sg], seg_ptr[sg + 1]):
            b = np.int64(seg_cls[s]) // size
            if last[b] != sg:
                last[b] = sg
                r = run_at[b]
                run_at[b] += 1
                run_start[r] = syn_at[b]
                run_blk[r] = b
                run_seg[r] = sg
            order[syn_at[b]] = s
            syn_at[b] += 1
    return order, run_start, run_blk, run_seg, runs_in


@njit(cache=True)
def _fill_blocks(order, run_start, run_len, run_pos, seg_cls, seg_g, blk_cls, blk_g):  # pragma: no cover
    """Each run's synapses into its lane: entry run_pos + LANES·(place in the run)."""
    for r in range(run_start.shape[0]):
        p = run_pos[r]
        s0 = run_start[r]
        for j in range(run_len[r]):
            s = order[s0 + j]
            blk_cls[p + LANES * j] = seg_cls[s]
            blk_g[p + LANES * j] = seg_g[s]


def _segments(
    indptr: np.ndarray, syn_cls: np.ndarray, syn_w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The per-reversal layout of rows with more than SEGMENT_ROW synapses: each row's synapses
    ordered by their reversal potential E_syn = (g·E_syn)/g (stable: the file's order within
    one E_syn) and cut into runs of one E_syn (to 1e-9 mV). Synapses with g = 0 carry nothing and are left
    out. A row is laid out so only if it has at most a quarter as many runs as synapses
    (otherwise the per-run cost would exceed the saving) and all its E_syn are finite."""
    counts = np.diff(indptr)
    rows = np.flatnonzero(counts > SEGMENT_ROW)
    empty = (rows[:0].astype(np.int64), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.uint64),
             np.zeros(0), np.zeros(0, dtype=np.uint32), np.zeros(0))
    if not len(rows):
        return empty
    row_of = np.repeat(np.arange(len(counts)), counts)
    is_row = np.zeros(len(counts), dtype=bool)
    is_row[rows] = True
    take = is_row[row_of] & (syn_w[0] != 0.0)
    idx = np.flatnonzero(take)
    g = syn_w[0, idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        E = syn_w[1, idx] / g
    r = row_of[idx]
    # (g·E_syn)/g is E_syn to a few ulp: runs are cut on E_syn to 1e-9 mV, and each run uses its
    # first synapse's value (an error of a few ulp of E_syn, ≈1e-14 mV)
    key = np.round(E, 9)
    order = np.lexsort((idx, key, r))  # by row, then E_syn, then file order
    idx, g, E, r, key = idx[order], g[order], E[order], r[order], key[order]
    new_run = np.ones(len(idx), dtype=bool)
    new_run[1:] = (r[1:] != r[:-1]) | (key[1:] != key[:-1])
    run_start = np.flatnonzero(new_run)
    run_row = r[run_start]
    runs_per_row = np.bincount(run_row, minlength=len(counts))
    finite = np.ones(len(counts), dtype=bool)
    finite[r[~np.isfinite(E)]] = False
    ok_rows = rows[(runs_per_row[rows] * 4 <= counts[rows]) & finite[rows]]
    if not len(ok_rows):
        return empty
    is_ok = np.zeros(len(counts), dtype=bool)
    is_ok[ok_rows] = True
    keep = is_ok[r]
    idx, g, E, r, key = idx[keep], g[keep], E[keep], r[keep], key[keep]
    new_run = np.ones(len(idx), dtype=bool)
    new_run[1:] = (r[1:] != r[:-1]) | (key[1:] != key[:-1])
    run_start = np.flatnonzero(new_run)
    seg_ptr = np.append(run_start, len(idx)).astype(np.uint64)
    seg_E = E[run_start].astype(np.float64)
    run_row = r[run_start]
    # rows whose synapses all have g = 0 have no run: they still need their sums set (to 0)
    row_seg = np.searchsorted(run_row, ok_rows, side="left").astype(np.int64)
    row_seg = np.append(row_seg, len(run_start)).astype(np.int64)
    return (ok_rows.astype(np.int64), row_seg, seg_ptr, seg_E,
            np.ascontiguousarray(syn_cls[idx], dtype=np.uint32), np.ascontiguousarray(g, dtype=np.float64))


def compiled_net_arrays(net, block_classes: int | None = None) -> NetArrays:
    """:func:`net_arrays` of a :class:`~sns_compiler.compiler.CompiledNetwork`."""
    return net_arrays(net.nrn, net.cls_pre, net.cls_par, net.indptr, net.syn_cls, net.syn_w,
                      net.nap_idx, net.nap_par, block_classes)
