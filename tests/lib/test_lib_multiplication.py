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
    assert s["g_max"] == pytest.approx(rules.shunt(R=R, dE=-1))  # 20 µS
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
