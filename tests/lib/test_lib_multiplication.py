"""Multiplication (gating) template against the chained steady states of the §2.6 rules."""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0


@pytest.fixture(scope="module")
def mul() -> Harness:
    return Harness.template(lib("multiplication"), "multiplication")


def test_structure(mul: Harness) -> None:
    assert set(mul.ports) == {"a", "b", "out"}
    assert mul.count_neurons() == 4
    assert mul.synapse_counts() == {"transmit": 1, "shunt": 2}
    assert mul.graph.neurons["I_bias"][mul.index("inter")] == pytest.approx(R)  # the tonic drive
    (s,) = mul.synapses_between("b", "inter")
    # hand-derived (docs/library.md, multiplication.yaml): a target with tonic I = R·G_m sits at
    # U = (I + g·dE)/(G_m + g) under a full shunt; U = 0 needs g·|dE| = R·G_m, g = 20·1/1 = 20 µS
    assert s["g_max"] == pytest.approx(20.0, rel=1e-12)
    (s2,) = mul.synapses_between("inter", "out")
    assert s2["g_max"] == pytest.approx(20.0, rel=1e-12) and s2["dE"] == pytest.approx(-1.0)
    # the multiplicand's k = 1 transmission: g = k·R·G_m/(dE − k·R) = 20/(220 − 20) = 0.1 µS
    (s3,) = mul.synapses_between("a", "out")
    assert s3["g_max"] == pytest.approx(0.1, rel=1e-12) and s3["dE"] == pytest.approx(220.0)
    mul.assert_connected()


def predicted(ua: float, ub: float) -> float:
    gs = rules.shunt(R=R, dE=-1.0)
    gt = rules.transmission(k=1, R=R, dE=220)
    ui = rules.steady_state(I_app=R, G_m=1, g=gs, a=ub / R, dE=-1.0)
    ai = rules.synaptic_activation(ui, R=R)
    return rules.steady_state(I_app=0, G_m=1, g=[gt, gs], a=[ua / R, ai], dE=[220, -1.0])


@pytest.mark.parametrize("ua,ub", [(20, 20), (20, 0), (20, 10), (10, 20), (10, 10)])
def test_product(mul: Harness, ua: float, ub: float) -> None:
    res = mul.run("200 ms", drive={"a": ("constant", ua), "b": ("constant", ub)})
    res.assert_steady("out", predicted(ua, ub), tol="0.02 mV")
    # and the chain approximates U_a·U_b/R within 6 % of R
    res.assert_steady("out", ua * ub / R, tol=0.06 * R)
