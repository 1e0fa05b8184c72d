"""The dense passes as a closed loop drives them (I_ext changed at every call of 5 steps, about a
third of the neurons moving, so most calls take the dense passes) against the baseline kernel
(benchmarks/kernel_baseline.py, which caches and lays out nothing): every step's V and every
call's h bit-identical; and the dense passes' own paths: exp arguments outside the inlined exp's
range, a division by zero."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_kernel_baseline import _baseline

import sns_compiler as sns
from sns_compiler.fields import NRN_C, NRN_GM, NRN_GMER
from sns_compiler.kernel import BUSY_CALLS, StepInputs, compiled_net_arrays, run_steps, state_arrays

ROOT = Path(__file__).resolve().parents[1]


def _drive(n: int, calls: int, seed: int) -> np.ndarray:
    """I_ext (nA) per call: sensors-like, a slow drive on a third of the neurons plus noise."""
    rng = np.random.default_rng(seed)
    on = rng.random(n) < 0.3
    base = rng.uniform(0.0, 6.0, n)
    phase = rng.uniform(0.0, 2 * np.pi, n)
    t = np.arange(calls)[:, None]
    return on * (base * (0.5 + 0.5 * np.sin(2 * np.pi * t / 400 + phase)) + rng.normal(0.0, 0.2, (calls, n)))


def _replay(net, drive: np.ndarray, trusted: bool, per: int = 5):
    """Both kernels through the calls of ``drive``: (V of every step, h after every call) of each,
    and how many calls took the dense passes."""
    kernel = _baseline()
    n = net.n_neurons
    sim = sns.Simulator(net, dt=0.1)
    st = state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), np.zeros(n), net.cls_pre.shape[0])
    if trusted:
        st.cache_dt[1] = 1.0  # (Simulator.trust_arrays)
    arrays = compiled_net_arrays(net)
    V, h, I_old = net.V0.copy(), sim.h.copy(), np.zeros(n)
    w = np.zeros((6, max(n, net.cls_pre.shape[0], 1)))
    w[0] = np.nan
    rec_idx = np.arange(n, dtype=np.int64)
    ch_vals, ch_ptr, e = np.zeros((per, 0)), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    new, old, dense = [], [], 0
    for row in drive:
        st.I_ext[:] = I_old[:] = row
        dense += st.iwork[5 * n + 9] > 0
        rec_new, rec_old = np.zeros((per, n)), np.zeros((per, n))
        assert run_steps(per, 0.1, arrays, st, StepInputs(ch_vals, ch_ptr, e, rec_idx, rec_new), 1, 0) == per
        kernel(per, 0.1, V, h, net.nrn, I_old, net.cls_pre, net.cls_par, net.indptr, net.syn_cls, net.syn_w,
               net.nap_idx, net.nap_par[:9], ch_vals, ch_ptr, e, rec_idx, 1, rec_old, 0, w)
        new.append(np.concatenate((rec_new.ravel(), st.h)))
        old.append(np.concatenate((rec_old.ravel(), h)))
    return np.array(new), np.array(old), dense


@pytest.mark.parametrize("network", ["benchmarks/networks/walking_size.yaml",
                                     "networks/simroach2/simroach2.yaml"])
@pytest.mark.parametrize("trusted", [True, False])
def test_closed_loop_calls_bit_identical_to_the_baseline(network, trusted):
    net = sns.compile_file(ROOT / network)
    assert np.all(net.nap_par[9:] == 0.0)  # (m instantaneous, as the baseline kernel has it)
    calls = 1200
    new, old, dense = _replay(net, _drive(net.n_neurons, calls, 3), trusted)
    assert np.array_equal(new.view(np.uint64), old.view(np.uint64))  # every bit, -0.0 included
    assert dense > calls // 2 and dense < calls  # mostly the dense passes, some event-driven calls
    V = new[:, : 5 * net.n_neurons].reshape(-1, net.n_neurons)
    assert np.mean(V[1:] != V[:-1]) > 0.2  # a good share of the neurons move at each step


def _dense_calls(arrays, st, n_steps: int, dt: float = 0.1) -> None:
    """``n_steps`` steps by the dense passes (a state marked busy, as after a busy call)."""
    st.iwork[5 * st.V.shape[0] + 9] = BUSY_CALLS
    e = np.zeros(0, dtype=np.int64)
    run_steps(n_steps, dt, arrays, st, StepInputs(np.zeros((n_steps, 0)), np.zeros(1, dtype=np.int64), e, e,
                                                  np.zeros((0, 0))), 1, 0)


def _quiet_neuron(net) -> int:
    """A neuron without synapses or NaP (its G is G_m)."""
    empty = np.flatnonzero(np.diff(net.indptr) == 0)
    return int(np.setdiff1d(empty, net.nap_idx)[0])


def _state(net):
    sim = sns.Simulator(net, dt=0.1)
    n = net.n_neurons
    return state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), np.zeros(n), net.cls_pre.shape[0])


def test_exp_arguments_out_of_range_take_libm():
    """A neuron whose −G·dt/C is below −512 (exp underflows to 0: V jumps to V∞) and one where it
    is below 2^-54 in size (exp = 1): the dense passes give libm's exp there."""
    net = sns.compile_file(ROOT / "benchmarks/networks/walking_size.yaml")
    i = _quiet_neuron(net)
    nrn = net.nrn.copy()
    try:
        net.nrn[NRN_GM, i] = 1e5 * net.nrn[NRN_C, i]  # G·dt/C = 1e4
        net.nrn[NRN_GMER, i] = net.nrn[NRN_GM, i] * -40.0
        arrays = compiled_net_arrays(net)
        st = _state(net)
        _dense_calls(arrays, st, 1)
        assert st.work[5, i] == np.exp(-1e4) == 0.0  # the decay factor
        assert st.V[i] == st.work[6, i] == -40.0  # at V∞ (the dense passes leave it in work[6])
        net.nrn[NRN_GM, i] = 1e-30
        net.nrn[NRN_GMER, i] = 0.0
        _dense_calls(arrays, st, 1)
        x = -st.work[0, i] * 0.1 / net.nrn[NRN_C, i]
        assert 0.0 < -x < 2.0**-54 and st.work[5, i] == np.exp(x)
    finally:
        net.nrn[:] = nrn


def test_division_by_zero_raises():
    """G = 0 (no conductance at all) raises ZeroDivisionError in the dense passes, as numba's
    checked division did."""
    net = sns.compile_file(ROOT / "benchmarks/networks/walking_size.yaml")
    i = _quiet_neuron(net)
    nrn = net.nrn.copy()
    try:
        net.nrn[NRN_GM, i] = 0.0
        with pytest.raises(ZeroDivisionError):
            _dense_calls(compiled_net_arrays(net), _state(net), 1)
    finally:
        net.nrn[:] = nrn


def test_trusted_copies_follow_weights_changed_while_untrusted():
    """The dense passes copy the rows' weights once while the parameters stay trusted: weights
    changed in place after trust_arrays(False) and trusted again (no call in between) are used,
    whichever kind of steps comes next; every step as the baseline kernel's."""
    net = sns.compile_file(ROOT / "benchmarks/networks/walking_size.yaml")
    kernel = _baseline()
    n = net.n_neurons
    drive = _drive(n, 300, 5)
    sim = sns.Simulator(net, dt=0.1)
    st = state_arrays(net.V0.copy(), sim.h.copy(), sim.m.copy(), np.zeros(n), net.cls_pre.shape[0])
    st.cache_dt[1] = 1.0
    arrays = compiled_net_arrays(net)
    V, h, I_old = net.V0.copy(), sim.h.copy(), np.zeros(n)
    w = np.zeros((6, max(n, net.cls_pre.shape[0], 1)))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    inp = StepInputs(np.zeros((5, 0)), np.zeros(1, dtype=np.int64), e, e, np.zeros((0, 0)))
    syn0 = net.syn_w.copy()
    kept = 0
    try:
        for call, row in enumerate(drive):
            if call in (100, 200):
                st.cache_dt[1] = 0.0  # trust_arrays(False), the weights changed, trusted again
                net.syn_w[:, ::3] *= 1.5 if call == 100 else 0.5
                st.cache_dt[1] = 1.0
                st.iwork[5 * n + 9] = 0 if call == 100 else BUSY_CALLS  # event-driven, dense next
            st.I_ext[:] = I_old[:] = row
            run_steps(5, 0.1, arrays, st, inp, 1, 0)
            kernel(5, 0.1, V, h, net.nrn, I_old, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
                   net.syn_w, net.nap_idx, net.nap_par[:9], inp.ch_vals, inp.ch_ptr, e, e, 1,
                   np.zeros((0, 0)), 0, w)
            assert np.array_equal(st.V, V) and np.array_equal(st.h, h), call
            kept += arrays.copy_ok[0] == 1.0 and st.iwork[5 * n + 9] > 0  # copies kept, dense next
    finally:
        net.syn_w[:] = syn0
    assert kept > 100
