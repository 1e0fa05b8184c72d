"""The single-pass kernel with its decay cache against the kernel it replaced
(benchmarks/kernel_baseline.py, kept for the benchmarks): bit-identical results."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.kernel import StepInputs, compiled_net_arrays, run_steps, state_arrays

ROOT = Path(__file__).resolve().parents[1]


def _baseline():
    path = ROOT / "benchmarks" / "kernel_baseline.py"
    spec = importlib.util.spec_from_file_location("kernel_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["kernel_baseline"] = mod
    spec.loader.exec_module(mod)
    return mod.baseline_run_steps


def _run_new(net, dts, I_ext, ch):
    sim = sns.Simulator(net, dt=0.1)
    st = state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), I_ext, net.cls_pre.shape[0])
    arrays = compiled_net_arrays(net)
    e = np.zeros(0, dtype=np.int64)
    ch_vals, ch_ptr, ch_idx = ch
    out = []
    for dt, n in dts:  # changing dt between calls must not reuse a stale decay factor
        run_steps(n, dt, arrays, st, StepInputs(ch_vals[:n], ch_ptr, ch_idx, e, np.zeros((0, 0))), 1, 0)
        out.append(st.V.copy())
    return np.array(out), st.h


def _run_old(kernel, net, dts, I_ext, ch):
    V = net.V0.copy()
    sim = sns.Simulator(net, dt=0.1)
    h = sim.h.copy()
    w = np.zeros((6, max(net.n_neurons, net.cls_pre.shape[0], 1)))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    ch_vals, ch_ptr, ch_idx = ch
    out = []
    for dt, n in dts:
        kernel(n, dt, V, h, net.nrn, I_ext, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
               net.syn_w, net.nap_idx, net.nap_par[:9], ch_vals[:n], ch_ptr, ch_idx, e, 1,
               np.zeros((0, 0)), 0, w)
        out.append(V.copy())
    return np.array(out), h


@pytest.mark.parametrize("network", ["benchmarks/networks/walking_size.yaml",
                                     "bodies/simroach2/bench/simroach2_size.yaml",
                                     "networks/examples/half_center.yaml"])
def test_bit_identical_to_the_baseline_kernel(network):
    net = sns.compile_file(ROOT / network)
    rng = np.random.default_rng(7)
    I_ext = rng.uniform(0.0, 6.0, net.n_neurons) * (rng.random(net.n_neurons) < 0.3)
    # one input channel into every 7th neuron, a varying current
    idx = np.arange(0, net.n_neurons, 7, dtype=np.int64)
    ch = (rng.uniform(-2, 4, (3000, 1)), np.array([0, len(idx)], dtype=np.int64), idx)
    dts = [(0.1, 3000), (0.05, 2000), (0.1, 1000)]
    new, h_new = _run_new(net, dts, I_ext, ch)
    old, h_old = _run_old(_baseline(), net, dts, I_ext, ch)
    assert np.array_equal(new, old) and np.array_equal(h_new, h_old)
    assert np.ptp(new[-1]) > 1.0  # the network did something


def test_event_driven_steps_follow_every_change_between_calls():
    """The event-driven steps (a network without per-reversal rows) carry their caches from call
    to call: calls of 0..7 steps, with V, h, I_ext, every parameter array and dt changed in place
    between some of them, and two states sharing one network bundle, stay bit-identical to the
    baseline kernel, which caches nothing; so do the dense passes that take over after busy calls
    (the first ones, from V0) and the switches between both."""
    net = sns.compile_file(ROOT / "benchmarks/networks/walking_size.yaml")
    kernel = _baseline()
    rng = np.random.default_rng(11)
    n = net.n_neurons
    arrays = compiled_net_arrays(net)
    assert len(arrays.seg_rows) == 0  # the event-driven steps
    e = np.zeros(0, dtype=np.int64)
    idx = np.arange(3, n, 11, dtype=np.int64)
    ch_ptr = np.array([0, len(idx)], dtype=np.int64)
    sim = sns.Simulator(net, dt=0.1)
    states, refs = [], []
    for _ in range(2):
        I_ext = rng.uniform(0.0, 6.0, n) * (rng.random(n) < 0.3)
        states.append(state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), I_ext, net.cls_pre.shape[0]))
        w = np.zeros((6, max(n, net.cls_pre.shape[0], 1)))
        w[0] = np.nan
        refs.append([net.V0.copy(), sim.h.copy(), I_ext.copy(), w])
    nrn0, cls0, syn0, nap0 = net.nrn.copy(), net.cls_par.copy(), net.syn_w.copy(), net.nap_par.copy()
    kinds = ["V", "h", "I_ext", "nrn", "cls_par", "syn_w", "nap_par", "ch", "restore"]
    ch_now = 1.0
    seen = set()
    dt = 0.1
    modes = []
    try:
        for call in range(900):
            which = call % 2 if call >= 500 else 0  # the second state joins later
            st, (V, h, I_ext, w) = states[which], refs[which]
            kind = None
            if call in (800, 840):  # (every V then moves for a while: rarely)
                dt = 0.05 if dt == 0.1 else 0.1
                seen.add("dt")
            elif rng.random() < 0.08:
                kind = kinds[rng.integers(len(kinds))]
                seen.add(kind)
                j = rng.integers(n, size=3)
                if kind == "V":
                    st.V[j] = V[j] = rng.uniform(-80, -20, 3)
                elif kind == "h" and len(h):
                    q = rng.integers(len(h))
                    st.h[q] = h[q] = rng.random()
                elif kind == "I_ext":
                    st.I_ext[j] = I_ext[j] = rng.uniform(0, 6, 3)
                elif kind == "nrn":
                    net.nrn[rng.integers(4), j] *= rng.uniform(0.8, 1.2, 3)
                elif kind == "cls_par":
                    net.cls_par[0, rng.integers(net.cls_par.shape[1])] += rng.uniform(-3, 3)
                elif kind == "syn_w":
                    net.syn_w[:, rng.integers(net.syn_w.shape[1])] *= rng.uniform(0.5, 1.5)
                elif kind == "nap_par":
                    net.nap_par[0, rng.integers(net.nap_par.shape[1])] *= rng.uniform(0.9, 1.1)
                elif kind == "restore":
                    net.nrn[:], net.cls_par[:], net.syn_w[:], net.nap_par[:] = nrn0, cls0, syn0, nap0
            k = int(rng.integers(8)) if call >= 60 else 300  # (first towards rest)
            ch_vals = np.full((k, 1), ch_now)
            if kind == "ch":
                ch_vals[k // 2 :] = ch_now = rng.uniform(-2, 4)  # from the middle of this call on
            run_steps(k, dt, arrays, st, StepInputs(ch_vals, ch_ptr, idx, e, np.zeros((0, 0))), 1, 0)
            kernel(k, dt, V, h, net.nrn, I_ext, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
                   net.syn_w, net.nap_idx, net.nap_par[:9], ch_vals, ch_ptr, idx, e, 1, np.zeros((0, 0)), 0,
                   w)
            assert np.array_equal(st.V, V) and np.array_equal(st.h, h), (call, kind, np.abs(st.V - V).max())
            modes.append(st.iwork[5 * n + 9] > 0)  # the dense passes for a while after a busy call
    finally:
        net.nrn[:], net.cls_par[:], net.syn_w[:], net.nap_par[:] = nrn0, cls0, syn0, nap0
    assert seen == {*kinds, "dt"}
    assert sum(modes) >= 50 and len(modes) - sum(modes) >= 40  # both kinds of steps, and switches
    assert np.ptp(states[0].V) > 1.0
