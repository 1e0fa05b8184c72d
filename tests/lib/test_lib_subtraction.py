"""Subtraction template: structure and function.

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
