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
