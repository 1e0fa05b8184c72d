"""The kernel's NaP gates (m with its own τ_m, h with τ_h(V), initial states) against their
closed-form solutions, and the row layout (first synapse apart, short and long rows) against
the kernel it replaced on rows of every length."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.kernel import NAP_TAUM, NAP_TAUMMAX, SEGMENT_ROW, compiled_net_arrays

ROOT = Path(__file__).resolve().parents[1]

ONE_NAP = """
version: 1
neurons:
  n:
    C: "5 nF"
    G_m: "1 uS"
    E_r: "-60 mV"
    nap: {G_Na: "1.5 uS", dE_Na: "110 mV", S_m: "0.05 /mV", dE_m: "20 mV", K_m: 1,
          S_h: "-0.05 /mV", dE_h: "0 mV", K_h: 0.5, tau_h_max: "300 ms"}
"""


def _one_nap(
    tmp_path: Path, tau_m: float, G_Na: float | None = None, tau_m_max: float = 0.0
) -> sns.CompiledNetwork:
    path = tmp_path / "one.yaml"
    path.write_text(ONE_NAP)
    net = sns.compile_file(path)
    par = net.nap_par.copy()
    par[NAP_TAUM] = tau_m
    par[NAP_TAUMMAX] = tau_m_max
    if G_Na is not None:
        par[0] = G_Na
    net.nap_par = par
    return net


def _inf(K: float, S: float, E: float, V: float) -> float:
    return 1.0 / (1.0 + K * math.exp(S * (E - V)))


def test_gates_relax_exponentially_at_a_clamped_potential(tmp_path):
    # G_Na = 0: V stays at E_r = −60 mV, so m and h relax with constant time constants
    dt, tau_m = 0.1, 2.0
    net = _one_nap(tmp_path, tau_m, G_Na=0.0)
    sim = sns.Simulator(net, dt=dt)
    sim.set_state(m=np.array([0.0]), h=np.array([0.0]))  # AnimatLab's start: M = H = 0
    sim.advance(50)
    V = -60.0
    m_inf = _inf(1.0, 0.05, -40.0, V)  # E_m = E_r + 20 mV
    z = 0.5 * math.exp(-0.05 * (-60.0 - V))  # E_h = E_r
    h_inf = 1.0 / (1.0 + z)
    tau_h = 300.0 * h_inf * math.sqrt(z)
    assert sim.V[0] == pytest.approx(V, abs=1e-12)
    assert sim.m[0] == pytest.approx(m_inf * (1 - math.exp(-50 * dt / tau_m)), abs=1e-12)
    assert sim.h[0] == pytest.approx(h_inf * (1 - math.exp(-50 * dt / tau_h)), abs=1e-12)
    # and τ_m = 0 keeps m at m∞(V) from the first step
    sim0 = sns.Simulator(_one_nap(tmp_path, 0.0, G_Na=0.0), dt=dt)
    sim0.set_state(m=np.array([0.0]))
    sim0.advance(1)
    assert sim0.m[0] == pytest.approx(m_inf, abs=1e-15)


def test_voltage_dependent_m_gate_relaxes_with_tau_m_of_V(tmp_path):
    # τ_m(V) = τ_m,max·m∞(V)·√z_m(V), the form of τ_h: at a clamped V a plain exponential
    dt, tau_m_max = 0.1, 4.0
    for V in (-60.0, -45.0):
        net = _one_nap(tmp_path, 0.0, G_Na=0.0, tau_m_max=tau_m_max)
        net.V0[:] = V
        net.nrn[2] = 1.0 * V  # G_m·E_r with E_r moved to V: V stays clamped there
        sim = sns.Simulator(net, dt=dt)
        sim.set_state(m=np.array([0.0]))
        sim.advance(30)
        z = math.exp(0.05 * (-40.0 - V))
        m_inf = 1.0 / (1.0 + z)
        tau = tau_m_max * m_inf * math.sqrt(z)
        assert sim.V[0] == pytest.approx(V, abs=1e-12)
        assert sim.m[0] == pytest.approx(m_inf * (1 - math.exp(-30 * dt / tau)), abs=1e-12)


def test_one_step_uses_the_gates_of_the_previous_step(tmp_path):
    dt, tau_m = 0.1, 5.0
    net = _one_nap(tmp_path, tau_m)
    sim = sns.Simulator(net, dt=dt)
    m0, h0, V0 = 0.3, 0.6, -50.0
    sim.set_state(V=np.array([V0]), m=np.array([m0]), h=np.array([h0]))
    sim.advance(1)
    G_Na, E_Na = 1.5, 50.0
    g = G_Na * m0 * h0
    G = 1.0 + g
    V_inf = (1.0 * -60.0 + g * E_Na) / G
    V1 = V_inf + (V0 - V_inf) * math.exp(-G * dt / 5.0)
    assert sim.V[0] == pytest.approx(V1, abs=1e-12)
    m_inf = _inf(1.0, 0.05, -40.0, V0)
    assert sim.m[0] == pytest.approx(m_inf + (m0 - m_inf) * math.exp(-dt / tau_m), abs=1e-14)


def test_reset_starts_the_gates_at_steady_state_unless_given(tmp_path):
    net = _one_nap(tmp_path, 2.0)
    sim = sns.Simulator(net, dt=0.1)
    assert sim.m[0] == pytest.approx(_inf(1.0, 0.05, -40.0, -60.0), abs=1e-15)
    net.nap_m0 = np.array([0.0])
    net.nap_h0 = np.array([np.nan])  # NaN: steady state
    sim = sns.Simulator(net, dt=0.1)
    assert sim.m[0] == 0.0
    assert sim.h[0] == pytest.approx(1.0 / (1.0 + 0.5), abs=1e-15)


RANDOM_ROWS = """
version: 1
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
synapse_types:
  exc: {dE: "100 mV", g_max: "0.05 uS"}
  inh: {dE: "-40 mV", g_max: "0.08 uS"}
neurons:
  a: {type: nrn, count: 120}
  b: {type: nrn, count: 40}
  c: {type: nrn, count: 60}
synapses:
  - {from: a, to: c, type: exc, pattern: {random: {p: 0.012, seed: 6}}}
  - {from: a, to: a, type: exc, pattern: {random: {p: 0.04, seed: 3}}}
  - {from: a, to: b, type: inh, pattern: {random: {p: 0.05, seed: 4}}}
  - {from: b, to: a, type: inh, pattern: {random: {p: 0.03, seed: 5}}}
"""


def _baseline():
    path = ROOT / "benchmarks" / "kernel_baseline.py"
    spec = importlib.util.spec_from_file_location("kernel_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["kernel_baseline"] = mod
    spec.loader.exec_module(mod)
    return mod.baseline_run_steps


def test_rows_of_every_length_sum_as_one_loop_per_row(tmp_path):
    path = tmp_path / "rows.yaml"
    path.write_text(RANDOM_ROWS)
    net = sns.compile_file(path)
    counts = np.diff(net.indptr)
    arrays = compiled_net_arrays(net)
    # the layout really has every kind of row: empty, one, short (2..3) and long (≥ 4, ≥ 8), and
    # none summed per reversal (that layout is exact only to 1e-12 mV: tested below)
    assert (counts == 0).any() and (counts == 1).any() and len(arrays.short_rows) and (counts >= 8).any()
    assert counts.max() <= SEGMENT_ROW and len(arrays.seg_rows) == 0
    assert set(arrays.short_rows) == set(np.flatnonzero((counts >= 2) & (counts <= 3)))
    rng = np.random.default_rng(11)
    I_ext = rng.uniform(0.0, 25.0, net.n_neurons)
    sim = sns.Simulator(net, dt=0.1)
    sim.I_ext[:] = I_ext
    V, w = net.V0.copy(), np.zeros((6, max(net.n_neurons, net.cls_pre.shape[0])))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    old = _baseline()
    for _ in range(20):
        sim.advance(50)
        old(50, 0.1, V, np.zeros(0), net.nrn, I_ext, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
            net.syn_w, net.nap_idx, net.nap_par, np.zeros((50, 0)), np.zeros(1, dtype=np.int64), e, e, 1,
            np.zeros((0, 0)), 0, w)
        assert np.array_equal(sim.V, V)
    assert np.ptp(V) > 5.0  # the synapses did something


def _random_net(n: int, k: int, per_synapse_E: bool = False):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from kernel import random_graph

    from sns_compiler.compiler import compile_graph

    g = random_graph(n, k, seed=2)
    g.syn["g_max"][::37] = 0.0  # synapses that carry nothing are left out of the layout
    if per_synapse_E:  # every synapse its own reversal: too many runs, summed synapse by synapse
        g.syn["E_syn"] = np.random.default_rng(3).uniform(-100.0, 0.0, len(g.syn["E_syn"]))
    return compile_graph(g)


@pytest.mark.parametrize("per_synapse_E", [False, True])
def test_rows_of_many_synapses_summed_per_reversal_match_to_1e_12_mV(per_synapse_E):
    net = _random_net(600, 60, per_synapse_E)
    arrays = compiled_net_arrays(net)
    if per_synapse_E:
        assert len(arrays.seg_rows) == 0 and len(arrays.long_rows) == net.n_neurons
    else:
        assert len(arrays.seg_rows) == net.n_neurons and len(arrays.long_rows) == 0
        assert len(arrays.seg_E) <= 2 * net.n_neurons  # two reversal potentials in each row
        assert len(arrays.seg_g) == np.count_nonzero(net.syn_w[0])
    sim = sns.Simulator(net, dt=0.1)
    V, w = net.V0.copy(), np.zeros((6, max(net.n_neurons, net.cls_pre.shape[0])))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    old = _baseline()
    worst = 0.0
    for _ in range(10):
        sim.advance(100)
        old(100, 0.1, V, np.zeros(0), net.nrn, sim.I_ext, net.cls_pre, net.cls_par, net.indptr,
            net.syn_cls, net.syn_w, net.nap_idx, net.nap_par[:9], np.zeros((100, 0)),
            np.zeros(1, dtype=np.int64), e, e, 1, np.zeros((0, 0)), 0, w)
        worst = max(worst, float(np.abs(sim.V - V).max()))
    assert worst <= 1e-12
    assert np.ptp(V) > 5.0
    if per_synapse_E:
        assert worst == 0.0  # the synapse-by-synapse path is the previous kernel's sums


def test_weights_changed_in_place_are_used_and_copied_ones_after_reload(tmp_path):
    # a small network reads its weights at every step (the design tools set gains in place)
    path = tmp_path / "rows.yaml"
    path.write_text(RANDOM_ROWS)
    net = sns.compile_file(path)
    fresh = sns.compile_file(path)
    sim = sns.Simulator(net, dt=0.1)
    net.syn_w *= 3.0
    fresh.syn_w *= 3.0
    sim.I_ext[:] = 20.0
    ref = sns.Simulator(fresh, dt=0.1)
    ref.I_ext[:] = 20.0
    sim.advance(200)
    ref.advance(200)
    assert np.array_equal(sim.V, ref.V)
    # a network of long rows keeps its copy until reload_arrays
    big = _random_net(300, 40)
    bsim = sns.Simulator(big, dt=0.1)
    before = bsim._net_arrays.seg_g.copy()
    big.syn_w *= 2.0
    assert np.array_equal(bsim._net_arrays.seg_g, before)
    bsim.reload_arrays()
    assert np.array_equal(bsim._net_arrays.seg_g, 2.0 * before)


def test_class_blocks_one_block_up_to_the_limit_then_equal_blocks_of_at_most_the_size():
    from sns_compiler.kernel import BLOCK_CLASSES, ONE_BLOCK_CLASSES, class_blocks

    assert (ONE_BLOCK_CLASSES, BLOCK_CLASSES) == (4096, 16384)
    assert class_blocks(0) == 1
    assert class_blocks(600) == 600
    assert class_blocks(4096) == 4096  # one block
    assert class_blocks(4097) == 2049  # at least two blocks: ceil(4097 / 2)
    assert class_blocks(32768) == 16384  # two full blocks
    assert class_blocks(32769) == 10923  # ceil(32769 / 3): three blocks
    assert class_blocks(100_000) == 14286  # ceil(1e5 / 7): seven blocks


def _blocky_net():
    """400 neurons whose classes are their indices (thresholds shared): rows 0-99 of 60 random
    partners from 40-399 with three reversal potentials, rows 100-149 of 30 partners all among
    200-239 (one block of 40), rows 150-199 of two partners among 0-39 (short rows: a block no
    long row reaches), rows 200-299 of 20 partners from 40-399 with g = 0 on every fifth."""
    import dataclasses

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from kernel import random_graph

    from sns_compiler.compiler import compile_graph

    rng = np.random.default_rng(12)
    pre, post, E = [], [], []
    for i in range(100):
        pre.append(np.sort(rng.choice(np.arange(40, 400), 60, replace=False)))
        post.append(np.full(60, i))
        E.append(rng.choice([-100.0, -70.0, 0.0], 60))
    for i in range(100, 150):
        pre.append(np.sort(rng.choice(np.arange(200, 240), 30, replace=False)))
        post.append(np.full(30, i))
        E.append(rng.choice([-100.0, 0.0], 30))
    for i in range(150, 200):
        pre.append(np.array([2 * (i - 150) % 40, (2 * (i - 150) + 1) % 40]))
        post.append(np.full(2, i))
        E.append(np.array([0.0, -100.0]))
    for i in range(200, 300):
        pre.append(np.sort(rng.choice(np.arange(40, 400), 20, replace=False)))
        post.append(np.full(20, i))
        E.append(rng.choice([-100.0, 0.0], 20))
    pre, post, E = np.concatenate(pre), np.concatenate(post), np.concatenate(E)
    S = len(pre)
    g_max = rng.uniform(0.0, 0.02, S)
    g_max[(post >= 200) & (np.arange(S) % 5 == 0)] = 0.0
    g = random_graph(400, 1, seed=4)
    g = dataclasses.replace(
        g, pre=pre, post=post,
        syn={"g_max": g_max, "E_syn": E, "E_lo": np.full(S, -60.0), "E_hi": np.full(S, -40.0)},
        syn_type=np.zeros(S, dtype=np.int32), syn_stmt=np.zeros(S, dtype=np.int32),
    )
    net = compile_graph(g)
    assert np.array_equal(net.cls_pre, np.arange(400))
    return net


def test_column_blocked_layout_holds_each_segment_once_block_by_block():
    net = _blocky_net()
    one = compiled_net_arrays(net)
    assert len(one.blk_sl) == 1 and len(one.seg_rows) == 250  # one block: the per-segment loops
    assert len(np.unique(np.round(one.seg_E, 9))) == 3  # (g·E_syn)/g: E_syn to a few ulp
    blk = compiled_net_arrays(net, 40)
    n_seg, lanes = len(blk.seg_E), 8
    assert len(blk.blk_sl) == 11 and len(blk.seg_g) == 0  # ten blocks of 40 classes
    assert blk.blk_sl[1] == blk.blk_sl[0]  # block 0 (classes 0-39): only short rows reach it
    assert np.array_equal(blk.seg_ptr, one.seg_ptr) and np.array_equal(blk.seg_E, one.seg_E)
    got = [[] for _ in range(n_seg)]
    blocks_of = [set() for _ in range(n_seg)]
    for b in range(10):
        in_block = []
        for q in range(blk.blk_sl[b], blk.blk_sl[b + 1]):
            s, end = int(blk.blk_ptr[q]), int(blk.blk_ptr[q + 1])
            assert (end - s) % lanes == 0 and end > s
            segs = blk.blk_seg[lanes * q : lanes * q + lanes]
            for ln, sg in enumerate(segs):
                cls, w = blk.blk_cls[s + ln : end : lanes], blk.blk_g[s + ln : end : lanes]
                pad = cls == 400
                assert np.all(w[pad] == 0.0) and np.all(np.diff(pad.astype(int)) >= 0)  # padding at the end
                if sg == n_seg:
                    assert pad.all()
                    continue
                in_block.append(sg)
                assert np.all(cls[~pad] // 40 == b)  # every entry in its block's classes
                got[sg].append((cls[~pad], w[~pad]))
                blocks_of[sg].add(b)
        assert len(in_block) == len(set(in_block))  # a segment once per block
    for sg in range(n_seg):  # each segment's synapses, block by block in the file's order
        s, end = int(one.seg_ptr[sg]), int(one.seg_ptr[sg + 1])
        cls = np.concatenate([c for c, _ in got[sg]])
        w = np.concatenate([x for _, x in got[sg]])
        order = np.argsort(one.seg_cls[s:end] // 40, kind="stable")
        assert np.array_equal(cls, one.seg_cls[s:end][order])
        assert np.array_equal(w, one.seg_g[s:end][order])
    rows_one_block = one.seg_rows[(one.seg_rows >= 100) & (one.seg_rows < 150)]
    assert len(rows_one_block) == 50
    r = np.searchsorted(one.seg_rows, 120)
    assert all(blocks_of[sg] == {5} for sg in range(one.row_seg[r], one.row_seg[r + 1]))
    assert max(len(b) for b in blocks_of) > 5  # and segments spread over many blocks


@pytest.mark.parametrize("block_classes", [None, 40, 7, 1])
def test_column_blocked_rows_match_the_previous_kernel_to_1e_12_mV(block_classes):
    net = _blocky_net()
    sim = sns.Simulator(net, dt=0.1)
    sim.block_classes = block_classes
    sim.reload_arrays()
    if block_classes is not None:
        assert len(sim._net_arrays.blk_sl) - 1 == -(-400 // block_classes)
    rng = np.random.default_rng(5)
    sim.I_ext[:] = rng.uniform(0.0, 30.0, 400)
    V, w = net.V0.copy(), np.zeros((6, 400))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    old = _baseline()
    worst = 0.0
    for _ in range(10):
        sim.advance(100)
        old(100, 0.1, V, np.zeros(0), net.nrn, sim.I_ext, net.cls_pre, net.cls_par, net.indptr,
            net.syn_cls, net.syn_w, net.nap_idx, net.nap_par[:9], np.zeros((100, 0)),
            np.zeros(1, dtype=np.int64), e, e, 1, np.zeros((0, 0)), 0, w)
        worst = max(worst, float(np.abs(sim.V - V).max()))
    assert worst <= 1e-12
    assert np.ptp(V) > 5.0


def test_column_blocked_parallel_kernel_matches_serial():
    net = _blocky_net()
    ser, par = sns.Simulator(net, dt=0.1), sns.Simulator(net, dt=0.1, threads=2)
    for sim in (ser, par):
        sim.block_classes = 40
        sim.reload_arrays()
        sim.I_ext[:] = 20.0
        sim.advance(300)
    assert np.array_equal(ser.V, par.V)
    assert np.ptp(ser.V) > 1.0


def test_column_blocked_weights_are_copied_until_reload():
    net = _blocky_net()
    sim = sns.Simulator(net, dt=0.1)
    sim.block_classes = 40
    sim.reload_arrays()
    before = sim._net_arrays.blk_g.copy()
    net.syn_w *= 2.0
    assert np.array_equal(sim._net_arrays.blk_g, before)
    sim.reload_arrays()
    assert len(sim._net_arrays.blk_sl) == 11  # the block size is kept
    assert np.array_equal(sim._net_arrays.blk_g, 2.0 * before)


def test_entry_points_are_shared_only_between_arguments_of_the_same_types():
    from sns_compiler.kernel import _fingerprint

    a = np.zeros((3, 4))
    ro = a.copy()
    ro.flags.writeable = False
    same = [np.ones((3, 4)), (np.zeros((3, 4)),)]
    assert _fingerprint(a) == _fingerprint(same[0])
    others = [a.T, a[:, ::2], a.astype(np.float32), a.reshape(12), ro, a.astype(np.int64)]
    prints = {_fingerprint(x) for x in others}
    assert len(prints) == len(others) and _fingerprint(a) not in prints
    assert _fingerprint((a, 1, 0.5)) != _fingerprint((a, 1.0, 0.5))  # an int is not a float
    # two networks of one layout share the compiled entry; each still gets its own results
    net = _blocky_net()
    sims = [sns.Simulator(net, dt=0.1) for _ in range(2)]
    sims[1].I_ext[:] = 10.0
    for sim in sims:
        sim.advance(100)
    assert np.abs(sims[0].V - sims[1].V).max() > 1.0
    ref = sns.Simulator(net, dt=0.1)
    ref.I_ext[:] = 10.0
    ref.run(10.0)  # another call path (recording): another entry
    assert np.array_equal(ref.V, sims[1].V)



@pytest.mark.parametrize("tau_m, tau_m_max", [(0.0, 0.0), (3.0, 0.0), (0.0, 4.0)])
def test_event_driven_steps_take_up_gates_set_between_calls(tmp_path, tau_m, tau_m_max):
    """The event-driven steps skip a NaP neuron whose gates rest at an unchanged V, and carry
    that over calls: m, h and V set on a neuron at rest between calls of 0..7 steps are taken
    up, bit-identical to fresh state arrays at every call (which recompute everything)."""
    from sns_compiler.kernel import StepInputs, run_steps, state_arrays

    net = _one_nap(tmp_path, tau_m, tau_m_max=tau_m_max)
    arrays = compiled_net_arrays(net)
    assert len(arrays.seg_rows) == 0
    sim = sns.Simulator(net, dt=0.1)
    I_ext = np.zeros(1)
    st = state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), I_ext, 0)
    e = np.zeros(0, dtype=np.int64)
    rng = np.random.default_rng(5)

    def run(k: int, fresh: bool) -> None:
        inp = StepInputs(np.zeros((k, 0)), np.zeros(1, dtype=np.int64), e, e, np.zeros((0, 0)))
        ref = state_arrays(st.V.copy(), st.h.copy(), st.m.copy(), I_ext, 0)
        before = (st.V.copy(), st.h.copy(), st.m.copy())
        run_steps(k, 0.1, arrays, st, inp, 1, 0)
        if fresh:
            run_steps(k, 0.1, compiled_net_arrays(net), ref, inp, 1, 0)
            assert np.array_equal(st.V, ref.V) and np.array_equal(st.h, ref.h) and np.array_equal(st.m, ref.m)
        return before

    for what in ("m", "h", "V", "m", "h", "V"):
        run(300_000, False)  # to rest: V, h and m repeat bit for bit
        V, h, m = run(5, True)
        assert np.array_equal(V, st.V) and np.array_equal(h, st.h) and np.array_equal(m, st.m)
        getattr(st, what)[0] = rng.uniform(-70, -30) if what == "V" else rng.random()
        moved = 0
        for _ in range(30):
            V, h, m = run(int(rng.integers(8)), True)
            moved += not (np.array_equal(h, st.h) and np.array_equal(m, st.m))
        assert moved > 20 or (what == "m" and tau_m == tau_m_max == 0.0)  # (m instantaneous)


def test_event_driven_steps_take_a_compact_network():
    """A compact network (float32 weights) without per-reversal rows takes the event-driven
    steps: the same V as its weights in float64, weights changed in place between calls too."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from kernel import random_graph  # benchmarks/kernel.py

    from sns_compiler.compiler import compile_graph

    g = random_graph(300, 3, seed=4)
    nets = [compile_graph(g, compact=True), compile_graph(g)]
    assert nets[0].syn_w.dtype == np.float32 and len(compiled_net_arrays(nets[0]).seg_rows) == 0
    nets[1].syn_w[:] = nets[0].syn_w  # (the float32 values)
    sims = [sns.Simulator(net, dt=0.1) for net in nets]
    rng = np.random.default_rng(3)
    I_ext = rng.uniform(0, 20, 300) * (rng.random(300) < 0.3)
    for call in range(300):
        if call == 150:
            for net in nets:
                net.syn_w[0, ::7] *= 4
        for sim in sims:
            sim.I_ext[:] = I_ext
            sim.advance(5)
        assert np.array_equal(sims[0].V, sims[1].V), call
    assert np.ptp(sims[0].V) > 1.0
