"""Transmission, modulation, addition and subtraction templates: structure and function.

Every expected value comes from the design rules (sns_compiler.rules), never from a run.
"""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0
DE = 220.0


# ---------------------------------------------------------------- transmission
@pytest.fixture(scope="module")
def trans() -> Harness:
    return Harness.template(lib("transmission"), "transmission", params={"k": 1})


def test_transmission_structure(trans: Harness) -> None:
    assert set(trans.ports) == {"in", "out"}
    assert trans.ports["in"][0] == "in" and trans.ports["out"][0] == "out"
    assert trans.count_neurons() == 2
    assert trans.synapse_counts() == {"transmit": 1}
    (s,) = trans.synapses_between("in", "out")
    assert s["g_max"] == pytest.approx(rules.transmission(k=1, R=R, dE=DE))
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


# ---------------------------------------------------------------- modulation
@pytest.mark.parametrize("c", [0.05, 0.5])
def test_modulation_reaches_its_ratio(c: float) -> None:
    h = Harness.template(lib("modulation"), "modulation", params={"c": c})
    assert h.synapse_counts() == {"shunt": 1}
    (s,) = h.synapses_between("mod", "out")
    assert s["dE"] == pytest.approx(0.0)
    assert s["g_max"] == pytest.approx(rules.modulation(c=c))
    h.assert_connected()
    res = h.run("300 ms", drive={"in": ("constant", "20 nA"), "mod": ("step", "20 nA", "150 ms")})
    before = res.assert_steady("out", "20 mV", tol="0.05 mV", between=(100, 150))
    after = res.assert_steady("out", c * 20.0, tol="0.02 mV")
    assert after / before == pytest.approx(c, rel=0.01)


def test_modulation_midrange_follows_rule() -> None:
    h = Harness.template(lib("modulation"), "modulation", params={"c": 0.05})
    res = h.run("200 ms", drive={"in": ("constant", "20 nA"), "mod": ("constant", "10 nA")})
    pred = rules.steady_state(I_app=20, G_m=1, g=rules.modulation(c=0.05), a=0.5, dE=0)
    res.assert_steady("out", pred, tol="0.02 mV")  # 1.90 mV (sns-equations.md §2.3)
    assert pred == pytest.approx(1.90, abs=0.01)


# ---------------------------------------------------------------- addition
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


# ---------------------------------------------------------------- subtraction
@pytest.fixture(scope="module")
def sub() -> Harness:
    return Harness.template(lib("subtraction"), "subtraction")


def test_subtraction_structure(sub: Harness) -> None:
    assert set(sub.ports) == {"plus", "minus", "out"}
    assert sub.synapse_counts() == {"exc": 1, "inh": 1}
    (e,) = sub.synapses_between("plus", "out")
    (i,) = sub.synapses_between("minus", "out")
    assert i["g_max"] == pytest.approx(0.55)  # §2.5 worked example
    # cancellation of *any* equal inputs needs g_exc·dE_exc = −g_inh·dE_inh
    assert e["g_max"] * e["dE"] == pytest.approx(-i["g_max"] * i["dE"])
    sub.assert_connected()


@pytest.mark.parametrize("u", [20.0, 10.0, 5.0])
def test_subtraction_cancels_equal_inputs(sub: Harness, u: float) -> None:
    res = sub.run("200 ms", drive={"plus": ("constant", u), "minus": ("constant", u)})
    res.assert_steady("out", 0.0, tol="0.01 mV")


@pytest.mark.parametrize("u1,u2", [(20.0, 0.0), (20.0, 10.0), (10.0, 5.0), (5.0, 20.0)])
def test_subtraction_table(sub: Harness, u1: float, u2: float) -> None:
    res = sub.run("200 ms", drive={"plus": ("constant", u1), "minus": ("constant", u2)})
    ge = rules.transmission(k=1, R=R, dE=DE)
    gi = rules.subtraction(g_exc=ge, dE_exc=DE, dE=-40)
    pred = rules.steady_state(I_app=0, G_m=1, g=[ge, gi], a=[u1 / R, u2 / R], dE=[DE, -40])
    res.assert_steady("out", pred, tol="0.02 mV")
    if u2 > u1:
        assert pred < 0  # rectified: activates nothing downstream
