"""Modulation template: structure and function.

Every expected value comes from the design rules (sns_compiler.rules), never from a run.
"""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0
DE = 220.0


@pytest.mark.parametrize("c", [0.05, 0.5])
def test_modulation_reaches_its_ratio(c: float) -> None:
    h = Harness.template(lib("modulation"), "modulation", params={"c": c})
    assert h.synapse_counts() == {"shunt": 1}
    (s,) = h.synapses_between("mod", "out")
    assert s["dE"] == pytest.approx(0.0)
    # hand-derived (docs/library.md, modulation.yaml): with dE = 0 the post neuron driven by I sits at
    # U = I/(G_m + g); scaling it by c at a = 1 needs G_m + g = G_m/c, g = G_m(1/c − 1):
    # c = 0.05 → 19 µS, c = 0.5 → 1 µS
    assert s["g_max"] == pytest.approx({0.05: 19.0, 0.5: 1.0}[c], rel=1e-12)
    h.assert_connected()
    res = h.run("300 ms", drive={"in": ("constant", "20 nA"), "mod": ("step", "20 nA", "150 ms")})
    before = res.assert_steady("out", "20 mV", tol="0.05 mV", between=(100, 150))
    after = res.assert_steady("out", c * 20.0, tol="0.02 mV")
    assert after / before == pytest.approx(c, rel=0.01)


def test_modulation_midrange_follows_rule() -> None:
    h = Harness.template(lib("modulation"), "modulation", params={"c": 0.05})
    res = h.run("200 ms", drive={"in": ("constant", "20 nA"), "mod": ("constant", "10 nA")})
    pred = rules.steady_state(I_app=20, G_m=1, g=rules.modulation(c=0.05), a=0.5, dE=0)
    res.assert_steady("out", pred, tol="0.02 mV")  # 1.90 mV (docs/equations.md §2.3)
    assert pred == pytest.approx(1.90, abs=0.01)
