"""The neuron and synapse equations against hand-derived and analytic values."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler import rules


def _net(write, body: str):
    return sns.compile_file(write("version: 1\n" + body))


def test_membrane_time_constant_is_C_over_Gm(write):
    # C = 10 nF, G_m = 2 µS: tau = 5 ms; a 10 nA step gives U∞ = I/G_m = 5 mV.
    net = _net(
        write,
        """
neurons:
  a: {C: "10 nF", G_m: "2 uS", E_r: "-70 mV"}
inputs:
  i: {targets: [a], scale: "1 nA"}
""",
    )
    sim = sns.Simulator(net, dt=0.05)
    rec = sim.run(20.0, stimuli=[{"input": "i", "kind": "constant", "value": 10.0}])
    U = rec["a"] + 70.0
    expected = 5.0 * (1.0 - np.exp(-rec.t / 5.0))
    # exponential Euler is exact for conductances held constant over the step
    np.testing.assert_allclose(U, expected, rtol=0, atol=1e-12)
    k = int(round(5.0 / 0.05))
    assert U[k] == pytest.approx(5.0 * (1 - math.exp(-1)), abs=1e-12)


def test_exponential_euler_matches_analytic_with_constant_synaptic_conductance(write):
    # pre is held at U = 10 mV (bias 10 nA, G_m 1): a = 0.5, G_s = 0.5·g. post decays to
    # U* = g·a·ΔE/(G_m + g·a) with rate (G_m + g·a)/C, exactly.
    net = _net(
        write,
        """
neurons:
  pre: {I_bias: "10 nA", V0: "-50 mV"}
  post: {C: "8 nF", G_m: "0.5 uS"}
synapses:
  - {from: pre, to: post, type: s}
synapse_types:
  s: {g_max: "0.3 uS", dE: "100 mV"}
""",
    )
    for dt in (0.01, 0.5, 2.0):
        sim = sns.Simulator(net, dt=dt)
        rec = sim.run(100.0, record=["post"])
        ga = 0.3 * 0.5
        G = 0.5 + ga
        Ustar = ga * 100.0 / G
        expected = Ustar * (1 - np.exp(-rec.t * G / 8.0))
        np.testing.assert_allclose(rec["post"] + 60.0, expected, atol=1e-11)


def _steady(net, duration=2000.0, dt=0.1):
    sim = sns.Simulator(net, dt=dt)
    rec = sim.run(duration)
    return {n: rec[n][-1] for n in rec.names}


def test_steady_state_formula_several_inputs_and_clipping(write):
    # Three presynaptic neurons at U = 5, 25 (above R: a clipped to 1) and −5 mV (a = 0).
    net = _net(
        write,
        """
neurons:
  p1: {I_bias: "5 nA"}
  p2: {I_bias: "25 nA"}
  p3: {I_bias: "-5 nA"}
  post: {G_m: "1.5 uS", I_bias: "2 nA", E_r: "-65 mV"}
synapse_types:
  exc: {dE: "150 mV", g_max: "0.2 uS"}
  inh: {dE: "-30 mV", g_max: "0.8 uS"}
  exc2: {E_syn: "0 mV", g_max: "1.1 uS"}
synapses:
  - {from: p1, to: post, type: exc}
  - {from: p2, to: post, type: inh}
  - {from: p3, to: post, type: exc2}
""",
    )
    v = _steady(net)
    a = np.array([5 / 20, 1.0, 0.0])
    g = np.array([0.2, 0.8, 1.1])
    dE = np.array([150.0, -30.0, 65.0])
    expected = rules.steady_state(I_app=2.0, G_m=1.5, g=g, a=a, dE=dE)
    hand = (2.0 + 0.2 * 0.25 * 150 + 0.8 * 1.0 * -30) / (1.5 + 0.2 * 0.25 + 0.8)
    assert expected == pytest.approx(hand)
    assert v["post"] + 65.0 == pytest.approx(hand, abs=1e-9)
    assert v["p2"] + 60.0 == pytest.approx(25.0, abs=1e-9)


def test_activation_is_clipped_at_absolute_thresholds(write):
    # absolute thresholds E_lo = −55, E_hi = −45 mV: pre at −50 gives a = 0.5
    for bias, a in (("10 nA", 0.5), ("2 nA", 0.0), ("30 nA", 1.0), ("14 nA", 0.9)):
        net = _net(
            write,
            f"""
neurons:
  pre: {{I_bias: "{bias}"}}
  post: {{}}
synapse_types:
  s: {{E_syn: "0 mV", g_max: "1 uS", E_lo: "-55 mV", E_hi: "-45 mV"}}
synapses:
  - {{from: pre, to: post, type: s}}
""",
        )
        v = _steady(net)
        expected = (a * 60.0) / (1 + a)
        assert v["post"] + 60.0 == pytest.approx(expected, abs=1e-9), bias


def test_transmission_rule_worked_numbers(write):
    # docs/equations.md §2.2: k = 1, ΔE = 220 mV: U_pre = 5/10/15/20 → 5.37/10.48/15.35/20.00 mV
    for u_pre, u_post in ((5, 5.37), (10, 10.48), (15, 15.35), (20, 20.0)):
        net = _net(
            write,
            f"""
neurons:
  pre: {{I_bias: "{u_pre} nA"}}
  post: {{}}
synapse_types:
  t: {{dE: "220 mV", g_max: "transmission(k=1)"}}
synapses:
  - {{from: pre, to: post, type: t}}
""",
        )
        v = _steady(net)
        assert v["post"] + 60 == pytest.approx(u_post, abs=0.006)


def test_nap_neuron_designed_by_rule_rests_at_R(write):
    net = _net(
        write,
        """
neuron_types:
  hc:
    nap: {G_Na: "nap_rest_at_R()", dE_Na: "110 mV"}
neurons:
  at_R: {type: hc, V0: "-40 mV"}
  below: {type: hc, V0: "-43 mV"}
""",
    )
    g = net.nap_par[0]
    assert g[0] == pytest.approx(1.0485, abs=1e-4)
    sim = sns.Simulator(net, dt=0.1)
    rec = sim.run(3000.0)
    # started exactly at the designed equilibrium it stays there
    assert np.max(np.abs(rec["at_R"] + 40.0)) < 1e-9
    # and it is an attractor from nearby
    assert rec["below"][-1] == pytest.approx(-40.0, abs=0.01)


def test_nap_gating_matches_rules_module(write):
    # One step of h from a known state against the closed form h∞ + (h − h∞)·e^(−dt/τ_h)
    net = _net(
        write,
        """
neurons:
  n: {V0: "-52 mV", nap: {G_Na: "0 uS", dE_Na: "110 mV", tau_h_max: "300 ms"}}
""",
    )
    sim = sns.Simulator(net, dt=1.0)
    sim.set_state(h=np.array([0.9]))
    sim.advance(1)
    U = 8.0
    hinf = rules.h_inf(U, S_h=-0.05, E_h=0.0)
    tau = rules.tau_h(U, tau_h_max=300.0, S_h=-0.05, E_h=0.0)
    assert sim.h[0] == pytest.approx(hinf + (0.9 - hinf) * math.exp(-1.0 / tau), abs=1e-14)


def test_half_center_oscillates_with_tabulated_period():
    g = sns.load_graph("networks/examples/half_center.yaml")
    net = sns.compile_graph(g)
    rec = sns.Simulator(net, 0.1).run(8000.0)
    from sns_compiler.testing import crossings

    v = rec["hc.left"]
    late = rec.t > 2000
    p = np.diff(crossings(rec.t[late], v[late], 0.5 * (v.max() + v.min())))
    assert len(p) >= 4
    # docs/equations.md §1.5(b): delta = 0.1 mV -> 1.11 s
    assert np.mean(p) == pytest.approx(1110.0, rel=0.05)


def test_runs_are_bit_identical():
    net = sns.compile_file("networks/examples/half_center.yaml")
    r1 = sns.Simulator(net, 0.1).run(1500.0)
    r2 = sns.Simulator(net, 0.1).run(1500.0)
    assert np.array_equal(r1.V, r2.V)
    net2 = sns.compile_file("networks/examples/half_center.yaml")
    r3 = sns.Simulator(net2, 0.1).run(1500.0)
    assert np.array_equal(r1.V, r3.V)


def test_step_and_run_agree():
    net = sns.compile_file("networks/examples/transmission.yaml")
    a = sns.Simulator(net, 0.1)
    rec = a.run(100.0, stimuli=[{"input": "drive", "kind": "constant", "value": 7.0}])
    b = sns.Simulator(net, 0.1)
    for _ in range(1000):
        b.step({"drive": 7.0})
    np.testing.assert_array_equal(b.V, rec.V[-1])
    c = sns.Simulator(net, 0.1)
    c.I_ext[net.neuron_index("pre")] = 7.0
    c.advance(1000)
    np.testing.assert_array_equal(c.V, rec.V[-1])
    assert c.t == pytest.approx(100.0)


def test_parallel_kernel_matches_serial(write):
    from test_reference_crosscheck import NET

    net = sns.compile_file(write(NET))
    stim = [{"input": "drive", "kind": "constant", "value": 6.0}]
    a = sns.Simulator(net, 0.2).run(200.0, stimuli=stim)
    b = sns.Simulator(net, 0.2, threads=2).run(200.0, stimuli=stim)
    # each neuron's sums run in the same order on every thread: identical results
    assert np.array_equal(a.V, b.V)


def test_advance_applies_stimuli_like_run():
    # closed loop steps the network with advance(); its stimuli must act as in run()
    net = sns.compile_file("networks/examples/transmission.yaml")
    stim = [
        {"input": "drive", "kind": "pulse", "value": 15.0, "start": 20.0, "width": 30.0},
        {"input": "drive", "kind": "sine", "amplitude": 3.0, "frequency": 0.02},
    ]
    ref = sns.Simulator(net, 0.1).run(100.0, stimuli=stim)
    sim = sns.Simulator(net, 0.1)
    sim.set_stimuli(stim)
    for _ in range(500):
        sim.advance(2)
    np.testing.assert_array_equal(sim.V, ref.V[-1])
    with pytest.raises(sns.SNSError, match="no input channel 'nope'"):
        sim.set_stimuli([{"input": "nope", "kind": "constant", "value": 1.0}])


def test_the_kernels_exp_is_libms_bit_for_bit():
    """The kernel's inlined exp (glibc's algorithm) equals libm's exp, as numba calls it, bit for
    bit: arguments over the whole range, the kernel's (V differences of a few mV times S, −dt/τ),
    the ends of its fast range, the special values and random bit patterns."""
    from numba import njit

    from sns_compiler.kernel import _exp

    @njit
    def both(x, a, b):
        for i in range(x.shape[0]):
            a[i] = _exp(x[i])
            b[i] = np.exp(x[i])

    rng = np.random.default_rng(2)
    edges = [2.0**-54, 2.0**-53, 511.999, 512.0, 709.78, 709.79, 745.1, 745.2, 1e-300, 0.0]
    x = np.concatenate((
        rng.uniform(-746, 710, 400_000), rng.normal(0.0, 3.0, 400_000), -rng.exponential(0.01, 200_000),
        rng.uniform(-1e-3, 1e-3, 100_000), np.array(edges), -np.array(edges), [np.nan, np.inf, -np.inf],
        rng.integers(0, 2**63, 200_000, dtype=np.int64).view(np.float64),
        -rng.integers(0, 2**63, 200_000, dtype=np.int64).view(np.float64),
    ))
    a, b = np.empty_like(x), np.empty_like(x)
    both(x, a, b)
    same = (a.view(np.int64) == b.view(np.int64)) | (np.isnan(a) & np.isnan(b))
    assert same.all(), x[~same][:5]
    assert np.isfinite(b).sum() > 1_000_000
