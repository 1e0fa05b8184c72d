"""networks/lib/height.yaml: a stance leg's height error (leg length from three joints, a
reference, a stance-and-load gate).

Expected values are hand-derived from the steady state of one neuron,
U = (I_bias + Σ g·a·dE)/(G_m + Σ g·a), with a = U_pre/R clipped to [0, 1] (for the gate's
thresholded synapse a = (U − lo)/width clipped), and the rules' conductances.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sns_compiler.rules import addition, shunt, subtraction, transmission
from sns_compiler.testing import Harness

LIB = Path(__file__).resolve().parents[2] / "networks" / "lib" / "height.yaml"
K = (0.33, 0.40, 0.27)  # addition gains (Σ = 1), as a hind leg's


def _a(U: float, lo: float = 0.0, width: float = 20.0) -> float:
    return min(max((U - lo) / width, 0.0), 1.0)


def _length(U: tuple[float, float, float]) -> float:
    g = [addition(k=k, R=20, dE=220) for k in K]
    ga = [gi * _a(u) for gi, u in zip(g, U, strict=True)]
    return sum(x * 220 for x in ga) / (1 + sum(ga))


def _err(U_len: float, U_ref: float) -> float:
    ge = transmission(k=5, R=20, dE=220)
    gi = subtraction(g_exc=ge, dE_exc=220, dE=-40)
    return (ge * _a(U_len) * 220 + gi * _a(U_ref) * -40) / (1 + ge * _a(U_len) + gi * _a(U_ref))


def _harness(U_ref: float) -> Harness:
    return Harness.template(LIB, "height_control", params={
        "k1": K[0], "k2": K[1], "k3": K[2], "U_ref": f"{U_ref} mV", "gate_lo": "14 mV", "gate_width": "1 mV"})


def _drive(U, gate):
    return {"j1": ("constant", f"{U[0]} nA"), "j2": ("constant", f"{U[1]} nA"),
            "j3": ("constant", f"{U[2]} nA"), "gate": ("constant", f"{gate} nA")}


@pytest.mark.parametrize("U", [(10.0, 12.0, 9.0), (12.5, 13.5, 11.0)])
def test_length_is_the_weighted_sum_of_the_joints(U):
    """Two postures: 'length' is the addition's steady state (0.02 mV) and the ideal weighted
    sum Σk·U within its sub-additivity (the shared denominator 1 + Σg·a: here under 2.5 %)."""
    res = _harness(10.0).run("100 ms", drive=_drive(U, 20.0))
    ideal = sum(k * u for k, u in zip(K, U, strict=True))
    assert res.steady("length") == pytest.approx(_length(U), abs=0.02)
    assert res.steady("length") == pytest.approx(ideal, rel=0.025)
    assert res.steady("length") < ideal  # sub-additive


@pytest.mark.parametrize("U_ref", [8.0, 11.0])
def test_error_is_zero_at_the_reference_and_grows_as_the_leg_shortens(U_ref):
    """The reference set to the posture's own 'length' level cancels exactly (subtraction:
    g_exc·dE_exc = −g_inh·dE_inh); a posture 1 mV of each joint beyond it gives the rule's err."""
    U0 = (U_ref, U_ref, U_ref)
    ref = _length(U0)
    h = _harness(ref)
    res = h.run("100 ms", drive=_drive(U0, 20.0))
    assert abs(res.steady("err")) < 0.01
    U1 = tuple(u + 1.0 for u in U0)
    res = h.run("100 ms", drive=_drive(U1, 20.0))
    assert res.steady("err") == pytest.approx(_err(_length(U1), ref), abs=0.02)
    assert res.steady("err") > 0.5
    # a longer leg (joints 1 mV lower) gives no error: the output stays at or below rest
    res = h.run("100 ms", drive=_drive(tuple(u - 1.0 for u in U0), 20.0))
    assert res.steady("err") < 0.0


@pytest.mark.parametrize("gate, open_", [(0.0, False), (12.0, False), (14.5, None), (16.0, True),
                                         (20.0, True)])
def test_gate_passes_the_error_only_in_loaded_stance(gate, open_):
    """'out' = transmission(k = 1) of err with the gate open (interneuron fully shunted, at 0);
    closed (gate below 14 mV), the interneuron at R shunts 'out' below rest; half open at 14.5
    mV, the interneuron sits at (20 − 20·a)/(1 + 20·a) with a = 0.5."""
    ref = _length((10.0, 10.0, 10.0))
    U = (11.0, 11.0, 11.0)
    res = _harness(ref).run("100 ms", drive=_drive(U, gate))
    e = _err(_length(U), ref)
    gt = transmission(k=1, R=20, dE=220)
    gs = shunt(R=20, dE=-1)
    a_g = _a(gate, 14.0, 1.0)
    inter = (20 + gs * a_g * -1) / (1 + gs * a_g)
    expect = (gt * _a(e) * 220 + gs * _a(inter) * -1) / (1 + gt * _a(e) + gs * _a(inter))
    assert res.steady("inter") == pytest.approx(inter, abs=0.02)
    assert res.steady("out") == pytest.approx(expect, abs=0.02)
    if open_ is True:
        assert res.steady("out") > 0.9 * e
    elif open_ is False:
        assert res.steady("out") < 0.0  # activates nothing downstream
