"""Cruse influences 1-3 (SimRoach2 Table 2, Figure 6) acting on a receiving leg's swing trigger."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R = 20.0
PEP = 10.0  # the receiving leg's own PEP signal, half-way to threshold


def influence(n: int, **params: object) -> Harness:
    return Harness.template(lib("cruse"), f"cruse_influence_{n}", params=params)


def baseline() -> float:
    g = rules.addition(k=1, R=R, dE=220)
    return rules.steady_state(I_app=0, G_m=1, g=g, a=PEP / R, dE=220)


@pytest.mark.parametrize(
    "n,ports,neurons,synapses",
    [
        (1, {"pep", "swing", "trigger"}, 3, {"exc": 1, "inh": 1}),
        (2, {"pep", "stance", "trigger"}, 6, {"copy": 2, "exc": 1, "inh": 1, "add_pep": 1, "add_inf": 1}),
        (
            3,
            {"pep", "stance", "swing", "trigger"},
            8,
            {"mutual": 2, "clamp": 2, "to_int": 1, "exc": 1, "inh": 1, "add_pep": 1, "add_inf": 1},
        ),
    ],
)
def test_structure(n: int, ports: set[str], neurons: int, synapses: dict[str, int]) -> None:
    h = influence(n)
    assert set(h.ports) == ports
    assert h.count_neurons() == neurons
    assert h.synapse_counts() == synapses
    h.assert_connected()


def test_influence_1_inhibits_swing_start_while_posterior_leg_swings() -> None:
    h = influence(1)
    (inh,) = h.synapses_between("swing", "trigger")
    assert inh["dE"] < 0  # an inhibitory synapse
    res = h.run(
        "600 ms", drive={"pep": ("constant", R), "swing": ("step", R, "200 ms", "400 ms")}, record_every=5
    )
    res.assert_steady("trigger", R, tol="0.05 mV", between=(150, 200))  # free: at threshold R
    res.assert_steady("trigger", 0.0, tol="0.01 mV", between=(350, 400))  # cancelled exactly
    res.assert_steady("trigger", R, tol="0.05 mV", between=(550, 600))  # released after the swing
    # partial inhibition follows the subtraction rule
    res = h.run("200 ms", drive={"pep": ("constant", R), "swing": ("constant", 10.0)})
    g_e = rules.transmission(k=1, R=R, dE=220)
    g_i = rules.subtraction(g_exc=g_e, dE_exc=220, dE=-40)
    res.assert_steady("trigger", rules.steady_state(I_app=0, G_m=1, g=[g_e, g_i], a=[1, 0.5], dE=[220, -40]))


def test_influence_2_momentary_excitation_at_touch_down() -> None:
    tf, ts = 5.0, 100.0
    h = influence(2, tau_fast=tf, tau_slow=ts)
    res = h.run("900 ms", drive={"pep": ("constant", PEP), "stance": ("step", R, "200 ms")}, record_every=2)
    base = res.assert_steady("trigger", baseline(), tol="0.02 mV", between=(150, 200))
    t_star = rules.differentiator_peak_time(tau_fast=tf, tau_slow=ts)
    res.assert_peak(
        "diff.out",
        value=rules.differentiator_peak(k=0.5, dU=R, tau_fast=tf, tau_slow=ts),
        tol="7 %",
        time=t_star,
        time_tol="5 %",
        time_from=200,
    )
    peak, _ = res.peak("trigger")
    assert peak > base + 5.0  # a clear excitation of swing start ...
    res.assert_steady("trigger", base, tol="0.1 mV", between=(200 + 6 * ts, None))  # ... that decays


def test_influence_3_grows_with_time_in_stance_and_resets_in_swing() -> None:
    h = influence(3)
    res = h.run(
        "1500 ms",
        drive={
            "pep": ("constant", PEP),
            "stance": ("step", R, "200 ms", "900 ms"),
            "swing": ("pulse", R, 900.0, 50.0),
        },
        record_every=2,
    )
    base = res.assert_steady("trigger", baseline(), tol="0.02 mV", between=(150, 200))
    d = res.u("int.u1") - res.u("int.u2")
    # D ramps at g_in·(dE_in − U1)/C_int (rule integrator_rate with the synaptic current)
    u_mid = -40 + math.sqrt(1600 + 800)
    rate = rules.integrator_rate(I=0.01 * (194 - u_mid), C=50)
    w = (res.t > 215) & (res.t < 245)
    assert np.polyfit(res.t[w], d[w], 1)[0] == pytest.approx(rate, rel=0.03)
    # the trigger rises monotonically over the stance, increasing in strength with time
    w = (res.t > 205) & (res.t < 900)
    assert np.all(np.diff(res.u("trigger")[w]) > -1e-9)
    assert res.value_at("trigger", 500) > base + 5 and res.value_at("trigger", 890) > res.value_at(
        "trigger", 500
    )
    # swing resets it to the baseline and it stays there
    res.assert_steady("trigger", base, tol="0.02 mV", between=(1000, None))
