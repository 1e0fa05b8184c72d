"""networks/lib/stepping.yaml: position detectors, the leg switch, the commanded-position shaper.

Expected values are hand-derived from the steady state of one neuron,
U = (I_bias + Σ g·a·dE)/(G_m + Σ g·a), with a = U_pre/R clipped to [0, 1].
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sns_compiler.rules import level_shift
from sns_compiler.testing import Harness

LIB = Path(__file__).resolve().parents[2] / "networks" / "lib" / "stepping.yaml"


@pytest.mark.parametrize("U_in", [0.0, 2.5, 4.0, 5.0, 10.0])
def test_below_threshold_is_the_pep_detector(U_in):
    # relay 'input' (1 nF, G_m 1 µS) driven by U_in nA sits at U_in; the detector then reads
    # (5 − 40·0.5·U_in/20)/(1 + 0.5·U_in/20) = (5 − U_in)/(1 + U_in/40), clipped at 0 from below
    # only by the neuron's own dynamics: above threshold the inhibition drives it below rest
    h = Harness.template(LIB, "below_threshold", params={"U_th": "5 mV"})
    res = h.run("100 ms", drive={"in": ("constant", f"{U_in} nA")})
    expect = (5 - U_in) / (1 + U_in / 40)
    assert res.steady("out") == pytest.approx(expect, abs=0.02)


@pytest.mark.parametrize("U_in", [10.0, 15.0, 17.5, 20.0])
def test_above_threshold_is_the_aep_detector(U_in):
    # (−15 + (20/160)·(U_in/20)·160)/(1 + (20/160)·U_in/20) = (U_in − 15)/(1 + U_in/160)
    h = Harness.template(LIB, "above_threshold", params={"U_th": "15 mV"})
    res = h.run("100 ms", drive={"in": ("constant", f"{U_in} nA")})
    assert res.steady("out") == pytest.approx((U_in - 15) / (1 + U_in / 160), abs=0.02)


def test_leg_switch_flips_on_trigger_and_aep():
    h = Harness.template(LIB, "leg_switch")
    # the latch starts with its 'swing' side active; an AEP pulse puts it in stance, a trigger
    # pulse above trigger_on (4 mV) back in swing, one below it does nothing
    res = h.run("400 ms", drive={
        "aep": ("pulse", "10 nA", "20 ms", "10 ms"),
        "trigger": [("pulse", "3 nA", "120 ms", "10 ms"), ("pulse", "10 nA", "220 ms", "10 ms")],
    })
    assert res.value_at("swing", "15 ms") > 15 and res.value_at("stance", "15 ms") < 5
    assert res.value_at("stance", "100 ms") > 15 and res.value_at("swing", "100 ms") < 5
    assert res.value_at("stance", "200 ms") > 15  # the sub-threshold trigger did not flip it
    assert res.value_at("swing", "300 ms") > 15 and res.value_at("stance", "300 ms") < 5


def test_leg_switch_times_out_of_a_stance_that_never_reaches_its_pep():
    # time-out: τ = C/G_m = 100 ms charging towards ≈ R; it crosses 17 mV after about
    # τ·ln(R'/(R' − 17)) with R' its level; a stance without any trigger ends by itself
    h = Harness.template(LIB, "leg_switch")
    res = h.run("800 ms", drive={"aep": ("pulse", "10 nA", "10 ms", "10 ms")})
    assert res.value_at("stance", "50 ms") > 15
    t_swing = next(t for t, u in zip(res.t, res.u("swing"), strict=True) if t > 50 and u > 10)
    assert 100 < t_swing < 500  # the stance lasted between one and five time constants
    # and 'stand' vetoes it: no swing at all
    res = h.run("800 ms", drive={"aep": ("pulse", "10 nA", "10 ms", "10 ms"), "stand": ("constant", "20 nA")})
    assert res.bounds("swing", between=("50 ms", None))[1] < 5


def test_cp_shaper_interneurons_follow_and_are_shunted():
    h = Harness.template(LIB, "cp_shaper", params={"c_stride": 0.5, "c_hold": 0.05})
    res = h.run("300 ms", drive={"swing": ("constant", "20 nA"),
                                 "stride": ("step", "20 nA", "100 ms"),
                                 "hold": ("step", "20 nA", "200 ms")})
    # follow: transmission k = 1 at dE = 160 mV → 20 mV; the stance interneuron stays at rest
    assert res.steady("m_swing", between=("80 ms", "100 ms")) == pytest.approx(20.0, abs=0.2)
    assert abs(res.steady("m_stance", between=("80 ms", "100 ms"))) < 0.01
    # shunting synapse g = G_m(1/c − 1) at E_r: U = g_f·160/(1 + g_f + g_s) with g_f = 1/7 µS
    g_f = 20 / 140
    for lo, hi, g_s in (("180 ms", "200 ms", 1.0), ("280 ms", "300 ms", 1.0 + 19.0)):
        expect = g_f * 160 / (1 + g_f + g_s)
        assert res.steady("m_swing", between=(lo, hi)) == pytest.approx(expect, rel=0.01)


def test_level_shift_rule_by_hand():
    # U0 = 10 mV, dU = +5 mV through dE = 160 mV: (10 + 160 g)/(1 + g) = 15 → g = 5/145
    assert level_shift(dU=5, U0=10, dE=160) == pytest.approx(5 / 145)
    assert level_shift(dU=-5, U0=10, dE=-40) == pytest.approx(5 / 45)
    assert level_shift(dU=-5, U0=10, dE=160) == 0.0 and level_shift(dU=5, U0=10, dE=-40) == 0.0
    assert level_shift(dU=0, U0=10, dE=160) == 0.0
