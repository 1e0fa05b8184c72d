"""The serial Simulator calls the kernel through one boxed argument (sns_compiler.kernel.KernelBox):
its results must be bit-identical to calling ``kernel.run_steps`` with the bundles themselves,
for every kind of call (advance, stimuli, recording), a box made again when the bundles are
replaced (reload_arrays), and boxes of different array types kept apart."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.kernel import KernelBox, StepInputs, _fingerprint, run_steps

ROOT = Path(__file__).resolve().parents[1]
WALKING = ROOT / "benchmarks" / "networks" / "walking_size.yaml"


@pytest.fixture(scope="module")
def net():
    return sns.compile_file(WALKING)


def _direct(sim: sns.Simulator, n: int) -> None:
    """``n`` steps of ``sim`` through ``run_steps`` on its bundles, no inputs."""
    inputs = StepInputs(np.zeros((0, 0)), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64),
                        np.zeros(0, dtype=np.int64), np.zeros((0, 0)))
    run_steps(n, sim.dt, sim._net_arrays, sim._state, inputs, 1, 0)


def test_advance_through_the_box_equals_the_direct_kernel(net):
    boxed, direct = sns.Simulator(net, 0.1), sns.Simulator(net, 0.1)
    rng = np.random.default_rng(3)
    for k in range(300):
        if k % 30 == 0:
            I = rng.uniform(0, 6, net.n_neurons) * (rng.random(net.n_neurons) < 0.3)
            boxed.I_ext[:] = I
            direct.I_ext[:] = I
        boxed.advance(5)
        _direct(direct, 5)
        assert np.array_equal(boxed.V, direct.V), k
    assert np.array_equal(boxed.h, direct.h) and np.array_equal(boxed.m, direct.m)
    assert isinstance(boxed._box, KernelBox)
    # the neurons moved: the comparison was not of two resting states
    assert np.ptp(boxed.V) > 10.0


def test_runs_with_recording_and_stimuli_equal_the_direct_kernel(net):
    """Simulator.run (recording, 20,000-step chunks) through the box against the same steps made
    by run_steps with a recording target of the same shape."""
    sim = sns.Simulator(net, 0.1)
    sim.I_ext[:] = 2.0
    rec = sim.run(50.0, record=["*"])
    ref = sns.Simulator(net, 0.1)
    ref.I_ext[:] = 2.0
    out = np.zeros((500, net.n_neurons))
    idx = np.arange(net.n_neurons, dtype=np.int64)
    inputs = StepInputs(np.zeros((0, 0)), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), idx, out)
    rows = run_steps(500, 0.1, ref._net_arrays, ref._state, inputs, 1, 0)
    assert rows == 500
    V = np.asarray(rec.V)
    assert np.array_equal(V[-500:], out)
    assert np.array_equal(sim.V, ref.V)


def test_reload_arrays_makes_a_new_box():
    """A box holds the bundles it was made with: after reload_arrays (new arrays, here the copied
    weights of a network of long rows) the next call uses the new ones, as a fresh simulator does;
    the old box would still sum the old weights."""
    from test_kernel_gates import _random_net

    big = _random_net(300, 40)
    sim = sns.Simulator(big, 0.1)
    sim.I_ext[:] = 20.0
    sim.advance(5)
    old, old_arrays = sim._box, sim._net_arrays
    assert sim._net_arrays.seg_g.shape[0] > 0  # rows long enough for copied weights
    big.syn_w *= 2.0
    sim.reload_arrays()
    assert sim._box is None
    ref = sns.Simulator(big, 0.1)
    ref.set_state(sim.V, sim.h, sim.m)
    ref.I_ext[:] = 20.0
    stale = sns.Simulator(big, 0.1)  # the old bundles (what the old box holds), same state
    stale._net_arrays = old_arrays
    stale.set_state(sim.V, sim.h, sim.m)
    stale.I_ext[:] = 20.0
    for s in (sim, ref, stale):
        s.advance(50)
    assert sim._box is not old
    assert np.array_equal(sim.V, ref.V)
    assert not np.array_equal(stale.V, ref.V)  # the old weights give another trajectory


def test_boxes_of_different_array_types_have_different_fingerprints():
    """The process-wide table of compiled entry points is keyed by the argument fingerprint: two
    boxes whose arrays differ in type (float32 weights of a compact network) must not share one."""
    g = sns.load_graph(WALKING)
    full, compact = sns.compile_graph(g), sns.compile_graph(g, compact=True)
    a, b = sns.Simulator(full, 0.1), sns.Simulator(compact, 0.1)
    assert a._net_arrays.syn_w.dtype != b._net_arrays.syn_w.dtype
    fa, fb = _fingerprint(a._boxed()), _fingerprint(b._boxed())
    assert fa != fb
    a.I_ext[:] = b.I_ext[:] = 2.5
    a.advance(5)
    b.advance(5)  # with a's entry point this would misread the float32 weights
    ref = sns.Simulator(compact, 0.1)
    ref.I_ext[:] = 2.5
    _direct(ref, 5)
    assert np.array_equal(b.V, ref.V)


@pytest.mark.parametrize("which", ["walking-sized", "simroach2 with its stimuli"])
def test_compile_makes_no_step_and_changes_nothing(which, net):
    """Simulator.compile (the closed loop's warm-up: advance(0)) leaves time, state and the next
    steps as they were: 300 steps, compile, 300 steps equal 600 steps, bit for bit (the
    walking-sized network, and SimRoach2's through its input channels)."""
    if which == "walking-sized":
        network, stim = net, []
    else:
        network = sns.compile_file(ROOT / "networks" / "simroach2" / "simroach2.yaml")
        stim = network.meta["stimuli"]
    runs = []
    for warm in (False, True):
        sim = sns.Simulator(network, 0.1)
        sim.set_stimuli(stim)
        sim.I_ext[:] = np.random.default_rng(4).uniform(0, 6, network.n_neurons)
        sim.advance(300)
        if warm:
            sim.compile()
            assert sim.steps == 300
        sim.advance(300)
        runs.append((sim.V.copy(), sim.h.copy(), sim.m.copy(), sim.t))
    assert all(np.array_equal(a, b) for a, b in zip(runs[0][:3], runs[1][:3], strict=True))
    assert runs[0][3] == runs[1][3]
    assert np.ptp(runs[0][0]) > 10.0  # the network moved


@pytest.mark.parametrize("then", ["advance", "advance with trust", "run without stimuli"])
def test_a_channel_current_ends_with_its_call(then):
    """An input channel's current lasts for the steps it is given in: one step({'walk': 20})
    then 2,000 steps without channels equal one step({'walk': 20}) then 2,000 step({'walk': 0})
    calls, bit for bit (before the fix the kernel kept adding the last channel currents: the
    walk command stayed on and V differed by up to 400 mV)."""
    net = sns.compile_file(ROOT / "networks" / "simroach2" / "simroach2.yaml")
    a, b = sns.Simulator(net, 0.1), sns.Simulator(net, 0.1)
    a.step({"walk": 20.0})
    b.step({"walk": 20.0})
    if then == "advance":
        a.advance(2000)
    elif then == "advance with trust":
        a.trust_arrays(True)
        for _ in range(400):
            a.advance(5)
    else:
        a.run(200.0, stimuli=[])
    for _ in range(2000):
        b.step({"walk": 0.0})
    assert np.array_equal(a.V, b.V)
    assert np.ptp(b.V) > 10.0


def test_reset_drops_channel_currents():
    """After reset() a simulator that had a channel current steps as a fresh one."""
    net = sns.compile_file(ROOT / "networks" / "simroach2" / "simroach2.yaml")
    a, fresh = sns.Simulator(net, 0.1), sns.Simulator(net, 0.1)
    a.step({"walk": 20.0})
    a.reset()
    a.advance(1000)
    fresh.advance(1000)
    assert np.array_equal(a.V, fresh.V)
