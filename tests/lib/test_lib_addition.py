"""Addition template: structure and function.

Every expected value comes from the design rules (sns_compiler.rules), never from a run.
"""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0
DE = 220.0


def test_addition_structure_and_sum() -> None:
    h = Harness.template(lib("addition"), "addition")
    assert set(h.ports) == {"a", "b", "out"}
    assert h.count_neurons() == 3
    assert h.synapse_counts() == {"add_a": 1, "add_b": 1}
    h.assert_connected()
    res = h.run("200 ms", drive={"a": ("constant", 10), "b": ("constant", 10)})
    # worked example of §2.4: 2·0.05·220/(1 + 0.1) = 20 mV
    g = rules.addition(k=1, R=R, dE=DE)
    pred = rules.steady_state(I_app=0, G_m=1, g=[g, g], a=[0.5, 0.5], dE=[DE, DE])
    assert pred == pytest.approx(20.0, abs=1e-9)
    res.assert_steady("out", pred, tol="0.02 mV")


def test_addition_single_input_and_gains() -> None:
    h = Harness.template(lib("addition"), "addition", params={"k1": 1, "k2": 0.5})
    res = h.run("200 ms", drive={"b": ("constant", R)})
    res.assert_steady("out", 0.5 * R, tol="0.05 mV")


def test_addition_of_seven_inputs_shares_one_denominator(tmp_path) -> None:
    """§2.4 generalised: n inputs of gains k_i onto one neuron, each through g_i = k_i·R/(dE − k_i·R)
    (derived by hand: U = g·dE/(G_m + g) = k·R at a = 1). At steady state the shared denominator
    gives U = Σ g_i·a_i·dE / (G_m + Σ g_i·a_i) with a_i = U_i/R. Seven inputs with distinct gains
    exercise both summation paths of the kernel (four at a time, then the rest one by one)."""
    ks = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    us = [20.0, 15.0, 10.0, 5.0, 20.0, 12.0, 8.0]  # U_i = I_i/G_m for a constant current I_i
    lines = [
        "version: 1",
        "neuron_types:",
        '  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}',
        "synapse_types:",
    ]
    lines += [f'  s{i}: {{dE: "220 mV", g_max: "{k * R / (DE - k * R)!r} uS"}}' for i, k in enumerate(ks)]
    lines += ["neurons:", "  sum: {type: nrn}"] + [f"  in{i}: {{type: nrn}}" for i in range(len(ks))]
    lines += ["synapses:"] + [f"  - {{from: in{i}, to: sum, type: s{i}}}" for i in range(len(ks))]
    lines += ["inputs:"] + [f'  d{i}: {{targets: [in{i}], scale: "1 nA"}}' for i in range(len(ks))]
    f = tmp_path / "add7.yaml"
    f.write_text("\n".join(lines) + "\n")
    h = Harness.network(f)
    res = h.run("300 ms", drive={f"d{i}": ("constant", u) for i, u in enumerate(us)})
    g = [k * R / (DE - k * R) for k in ks]
    ga = sum(gi * u / R for gi, u in zip(g, us, strict=True))
    pred = ga * DE / (1.0 + ga)
    res.assert_steady("sum", pred, tol="0.01 mV")
    # the sum is sub-additive: below Σ k_i·U_i
    assert pred < sum(k * u for k, u in zip(ks, us, strict=True))
