"""Division template: exact ratio c at U_b = R (U_a = R), rule-predicted elsewhere."""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0


@pytest.mark.parametrize("c", [0.5, 0.2])
def test_ratio_c(c: float) -> None:
    h = Harness.template(lib("division"), "division", params={"c": c})
    assert h.synapse_counts() == {"numerator": 1, "denominator": 1}
    (d,) = h.synapses_between("b", "out")
    assert d["dE"] == 0.0
    g1 = rules.transmission(k=1, R=R, dE=220)
    assert d["g_max"] == pytest.approx(rules.division_denominator(c=c, g_num=g1))
    h.assert_connected()
    res = h.run("400 ms", drive={"a": ("constant", R), "b": ("step", R, "200 ms")})
    top = res.assert_steady("out", R, tol="0.05 mV", between=(150, 200))
    bottom = res.assert_steady("out", c * R, tol="0.05 mV")
    assert bottom / top == pytest.approx(c, rel=0.005)


@pytest.mark.parametrize("ua,ub", [(20, 10), (10, 20), (10, 5)])
def test_rule_midrange(ua: float, ub: float) -> None:
    h = Harness.template(lib("division"), "division")
    res = h.run("200 ms", drive={"a": ("constant", ua), "b": ("constant", ub)})
    g1 = rules.division_numerator(k=1, R=R, dE=220)
    g2 = rules.division_denominator(c=0.5, g_num=g1)
    pred = rules.steady_state(I_app=0, G_m=1, g=[g1, g2], a=[ua / R, ub / R], dE=[220, 0])
    res.assert_steady("out", pred, tol="0.02 mV")
