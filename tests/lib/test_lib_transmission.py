"""Transmission template: structure and function.

Every expected value comes from the design rules (sns_compiler.rules), never from a run.
"""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0
DE = 220.0


@pytest.fixture(scope="module")
def trans() -> Harness:
    return Harness.template(lib("transmission"), "transmission", params={"k": 1})


def test_transmission_structure(trans: Harness) -> None:
    assert set(trans.ports) == {"in", "out"}
    assert trans.ports["in"][0] == "in" and trans.ports["out"][0] == "out"
    assert trans.count_neurons() == 2
    assert trans.synapse_counts() == {"transmit": 1}
    (s,) = trans.synapses_between("in", "out")
    # hand-derived (docs/library.md, transmission.yaml): U_post = g·dE/(G_m + g) at U_pre = R must be
    # k·R, so g = k·R·G_m/(dE − k·R) = 1·20·1/(220 − 20) = 0.1 µS
    assert s["g_max"] == pytest.approx(0.1, rel=1e-12)
    assert s["dE"] == pytest.approx(DE)
    trans.assert_connected()


def test_transmission_k1_full_scale(trans: Harness) -> None:
    res = trans.run("300 ms", drive={"in": ("step", "20 nA", "50 ms")})
    res.assert_steady("in", "20 mV", tol="0.01 mV")
    res.assert_steady("out", "20 mV", tol="0.05 mV")


@pytest.mark.parametrize("u_in", [5.0, 10.0, 15.0])
def test_transmission_midrange_within_5_percent(trans: Harness, u_in: float) -> None:
    res = trans.run("200 ms", drive={"in": ("constant", u_in)})
    g = rules.transmission(k=1, R=R, dE=DE)
    predicted = rules.steady_state(I_app=0, G_m=1, g=g, a=u_in / R, dE=DE)
    res.assert_steady("out", predicted, tol="0.02 mV")  # the simulator solves the rule's equation
    # near-linear: within 5 % of the value mid-range (10, 15 mV) and of R everywhere (5.37 at 5 mV)
    res.assert_steady("out", u_in, tol="5 %" if u_in >= 10 else 0.05 * R)


@pytest.mark.parametrize("k", [0.5, 2.0])
def test_transmission_other_gains(k: float) -> None:
    h = Harness.template(lib("transmission"), "transmission", params={"k": k})
    res = h.run("200 ms", drive={"in": ("constant", R)})
    res.assert_steady("out", k * R, tol="0.05 mV")


# g = k·R·G_m/(dE − k·R) by hand, R = 20 mV, G_m = 1 µS: k = 0.5, dE = 220 → 10/210; k = 2 → 40/180;
# k = 1, dE = 120 → 20/100; k = −0.5, dE = −40 (inhibition, dE < k·R = −10) → −10/−30
@pytest.mark.parametrize(
    ("k", "dE", "g"),
    [(0.5, 220.0, 10 / 210), (2.0, 220.0, 40 / 180), (1.0, 120.0, 0.2), (-0.5, -40.0, 1 / 3)],
)
def test_transmission_conductance_by_hand(k: float, dE: float, g: float) -> None:
    h = Harness.template(lib("transmission"), "transmission", params={"k": k, "dE": f"{dE} mV"})
    (s,) = h.synapses_between("in", "out")
    assert s["g_max"] == pytest.approx(g, rel=1e-12)
    assert s["dE"] == pytest.approx(dE)


def test_two_thresholds_from_one_neuron_act_independently(tmp_path) -> None:
    """One presynaptic neuron, two synapses with different lower thresholds (same upper one):
    each synapse has its own activation a = clip((U_pre − lo)/R_syn, 0, 1). By hand, with U_pre = 10 mV
    (10 nA into G_m = 1 µS): synapse 1 (lo 0, R 20 mV) a = 0.5; synapse 2 (lo 5, R 15 mV) a = 1/3.
    g = 0.1 µS, dE = 220 mV: U_post = g·a·dE/(G_m + g·a) = 11/1.05 = 10.476 mV and 7.333/1.0333 = 7.097 mV."""
    f = tmp_path / "thresholds.yaml"
    f.write_text(
        "version: 1\n"
        "neurons: {pre: {}, p1: {}, p2: {}}\n"
        "synapse_types:\n"
        '  s1: {dE: "220 mV", g_max: "0.1 uS", lo: "0 mV", R: "20 mV"}\n'
        '  s2: {dE: "220 mV", g_max: "0.1 uS", lo: "5 mV", R: "15 mV"}\n'
        "synapses: [{from: pre, to: p1, type: s1}, {from: pre, to: p2, type: s2}]\n"
        'inputs: {drive: {targets: [pre], scale: "1 nA"}}\n'
    )
    h = Harness.network(f)
    res = h.run("100 ms", drive={"drive": ("constant", 10)})
    res.assert_steady("p1", 0.1 * 0.5 * 220 / (1 + 0.1 * 0.5), tol="0.01 mV")
    res.assert_steady("p2", 0.1 / 3 * 220 / (1 + 0.1 / 3), tol="0.01 mV")
