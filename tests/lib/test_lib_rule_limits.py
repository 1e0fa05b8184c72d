"""The validity limits of the design rules the templates use, at their boundaries.

Each case is a value exactly at (or just past) a limit stated in the rule's docstring and in
docs/library.md; the rule must refuse it with a RuleError naming the argument. The values inside
the limits are checked by the templates' own tests (tests/lib/test_lib_*.py).
"""

from __future__ import annotations

import math

import pytest

from sns_compiler import rules
from sns_compiler.rules import RuleError

SNST = dict(G_m=1.0, G_Na=1.0485, S_m=0.05, E_m=20.0, S_h=-0.05, E_h=0.0, dE_Na=110.0, dE_syn=-40.0)


@pytest.mark.parametrize(
    ("call", "param", "text"),
    [
        # steady state: every g, a and dE finite
        (
            lambda: rules.steady_state(I_app=0, G_m=1, g=[0.1, math.inf], a=[1, 1], dE=[220, 220]),
            "g",
            "finite",
        ),
        (lambda: rules.steady_state(I_app=0, G_m=1, g=0.1, a=math.nan, dE=220), "a", "finite"),
        (lambda: rules.steady_state(I_app=0, G_m=1, g=0.1, a=1, dE=-math.inf), "dE", "finite"),
        # subtraction: dE_exc > 0 strictly (0 is refused), and g_exc·dE_exc + I_bias > 0 strictly
        (lambda: rules.subtraction(g_exc=0.1, dE_exc=0.0, dE=-40), "dE_exc", "must be > 0"),
        (lambda: rules.subtraction(g_exc=0.1, dE_exc=220, dE=-40, I_bias=-22.0), "I_bias", "found 0 nA"),
        # integrator centre: the mutual inhibition needs dE < 0 strictly
        (lambda: rules.integrator_mid(R=20, dE=0.0), "dE", "needs dE < 0"),
        # CPG: dE_syn < delta < dE_Na strictly
        (lambda: rules.cpg_g_syn(delta=110.0, **SNST), "delta", "needs delta < dE_Na"),
    ],
)
def test_rule_refuses_its_limit(call, param: str, text: str) -> None:
    with pytest.raises(RuleError) as e:
        call()
    assert e.value.param == param
    assert text in str(e.value)


def test_values_just_inside_the_limits_are_accepted() -> None:
    # subtraction: g_exc·dE_exc + I_bias = 22 − 21.9 = 0.1 nA > 0 → g = 0.1/40 = 0.0025 µS
    assert rules.subtraction(g_exc=0.1, dE_exc=220, dE=-40, I_bias=-21.9) == pytest.approx(0.0025)
    # integrator centre at dE = −40, R = 20: U = dE + sqrt(dE² − dE·R) = −40 + sqrt(2400) = 8.990 mV
    assert rules.integrator_mid(R=20, dE=-40) == pytest.approx(-40 + math.sqrt(2400))
    # the steady state with a finite input: (0 + 0.1·1·220)/(1 + 0.1) = 20 mV
    assert rules.steady_state(I_app=0, G_m=1, g=0.1, a=1, dE=220) == pytest.approx(20.0)
