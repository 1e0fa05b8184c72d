"""Simulator.trust_arrays: the promise that the network's parameter arrays are not changed in
place lets the kernel compare them once instead of at every call (sns_compiler.kernel). Results
must be bit-identical to the untrusted kernel whenever the promise is kept, and a change made
before the promise (or after it ends) must be taken up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def net():
    return sns.compile_file(ROOT / "benchmarks" / "networks" / "walking_size.yaml")


def _drive(sim, rng, calls):
    """``calls`` calls of 5 steps with I_ext changed every 50 calls; V after every call."""
    out = []
    for k in range(calls):
        if k % 50 == 0:
            sim.I_ext[:] = rng.uniform(0, 6, sim.I_ext.shape[0]) * (rng.random(sim.I_ext.shape[0]) < 0.3)
        sim.advance(5)
        out.append(sim.V.copy())
    return np.array(out)


def test_trusted_runs_equal_untrusted_ones(net):
    a, b = sns.Simulator(net, 0.1), sns.Simulator(net, 0.1)
    b.trust_arrays(True)
    va = _drive(a, np.random.default_rng(5), 400)
    vb = _drive(b, np.random.default_rng(5), 400)
    assert np.array_equal(va, vb)
    assert b._state.cache_dt[1] == 2.0  # trusted after its first event-driven call
    assert a._state.cache_dt[1] == 0.0


def test_a_change_before_the_promise_and_after_it_is_taken_up(net):
    w0 = net.syn_w.copy()
    try:
        ref, sim = sns.Simulator(net, 0.1), sns.Simulator(net, 0.1)
        _drive(ref, np.random.default_rng(7), 100)
        _drive(sim, np.random.default_rng(7), 100)
        # a weight changed in place, then the promise: the next call still compares once
        net.syn_w[0] *= 1.5
        net.syn_w[1] *= 1.5
        sim.trust_arrays(True)
        v_ref = _drive(ref, np.random.default_rng(8), 100)  # (ref compares at every call)
        v_sim = _drive(sim, np.random.default_rng(8), 100)
        assert np.array_equal(v_ref, v_sim)
        changed = v_ref
        # the promise ended: a change is taken up at the next call again
        sim.trust_arrays(False)
        net.syn_w[:] = w0
        v_ref = _drive(ref, np.random.default_rng(9), 100)
        v_sim = _drive(sim, np.random.default_rng(9), 100)
        assert np.array_equal(v_ref, v_sim)
        # and the change of weights did change the run (the test can fail): the same calls
        # without it differ
        ctrl = sns.Simulator(net, 0.1)
        _drive(ctrl, np.random.default_rng(7), 100)
        assert not np.array_equal(changed, _drive(ctrl, np.random.default_rng(8), 100))
    finally:
        net.syn_w[:] = w0


def test_the_closed_loop_trusts_for_its_run_only():
    from sns_compiler.body.closed_loop import run_closed_loop
    from sns_compiler.body.mapping import load_mapping

    mp = load_mapping(ROOT / "bodies" / "simroach2" / "simroach2.yaml")
    net = sns.compile_file(ROOT / "networks" / "simroach2" / "simroach2.yaml")
    sim = sns.Simulator(net, mp.dt_neural)
    seen = []
    orig = sim.trust_arrays

    def spy(on=True):
        seen.append(on)
        orig(on)

    sim.trust_arrays = spy  # type: ignore[method-assign]
    run_closed_loop(None, mp, 20.0, simulator=sim, progress=False)
    assert seen == [True, False] and sim._state.cache_dt[1] == 0.0
