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
