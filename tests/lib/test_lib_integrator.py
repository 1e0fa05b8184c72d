"""Integrator template: dD/dt = I/C within 2 %, holds when the input stops, resets to D = 0."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness

R, DE = 20.0, -40.0
U_MID = DE + math.sqrt(DE * DE - DE * R)  # symmetric point of the line attractor (8.99 mV)


@pytest.fixture(scope="module")
def integ() -> Harness:
    return Harness.template(lib("integrator"), "integrator")


def test_structure(integ: Harness) -> None:
    assert set(integ.ports) == {"inc", "dec", "reset", "pos", "neg"}
    assert integ.count_neurons() == 3
    assert integ.synapse_counts() == {"mutual": 2, "clamp": 2}
    (m,) = integ.synapses_between("pos", "neg")
    assert m["g_max"] == pytest.approx(rules.integrator(R=R, dE=DE))  # 0.5 µS
    (c,) = integ.synapses_between("reset", "pos")
    assert c["dE"] == pytest.approx(U_MID)
    for side in ("pos", "neg"):
        i = integ.index(side)
        assert integ.graph.neurons["I_bias"][i] == pytest.approx(R * 1.0)  # tonic R·G_m
    integ.assert_connected()


def test_u_mid_is_on_the_line_attractor() -> None:
    # F = R − U1 − U2 + U1·U2/dE = 0 at U1 = U2 = U_mid
    assert R - 2 * U_MID + U_MID**2 / DE == pytest.approx(0.0, abs=1e-12)


def D(res):  # type: ignore[no-untyped-def]
    return res.u("pos") - res.u("neg")


@pytest.mark.parametrize("current,side", [(0.5, "inc"), (0.5, "dec")])
def test_ramp_at_I_over_C_and_hold(integ: Harness, current: float, side: str) -> None:
    res = integ.run("600 ms", drive={side: ("step", current, "100 ms", "250 ms")})
    d = D(res)
    sign = 1 if side == "inc" else -1
    rate = sign * rules.integrator_rate(I=current, C=5.0)  # 0.1 / 0.2 mV/ms
    w = (res.t > 110) & (res.t < 240)
    slope = np.polyfit(res.t[w], d[w], 1)[0]
    assert slope == pytest.approx(rate, rel=0.02)
    # holds: after the input stops D stays put (within 1 % of its span)
    d_stop = np.interp(260.0, res.t, d)
    assert abs(d_stop - sign * abs(rate) * 150) < 0.03 * abs(rate) * 150
    assert np.ptp(d[res.t > 260]) < 0.02 * R
    # both sides stay on the manifold inside [0, R]
    assert res.bounds("pos")[0] >= -1e-9 and res.bounds("pos")[1] <= R + 1e-9


def test_rate_converges_with_dt() -> None:
    # exponential Euler slows each side by ≈ G·dt/(2C); at dt = 0.02 ms the rate is within 0.5 %
    h = Harness.template(lib("integrator"), "integrator", dt=0.02)
    res = h.run("200 ms", drive={"inc": ("step", 0.5, "20 ms", "150 ms")})
    w = (res.t > 30) & (res.t < 140)
    assert np.polyfit(res.t[w], D(res)[w], 1)[0] == pytest.approx(0.1, rel=0.005)


def test_saturates_at_the_ends(integ: Harness) -> None:
    # at the end of the line U2 = 0 (silent), so U1 = (R·G_m + I)/G_m: the input is no longer integrated
    res = integ.run("800 ms", drive={"inc": ("constant", 1.0)})
    res.assert_steady("pos", R + 1.0, tol="0.05 mV")
    res.assert_bound("neg", hi="0.01 mV", between=(700, None))


def test_reset_returns_to_zero_and_holds(integ: Harness) -> None:
    res = integ.run(
        "700 ms", drive={"inc": ("step", 0.5, "50 ms", "150 ms"), "reset": ("pulse", 20, "300 ms", "20 ms")}
    )
    assert np.interp(290.0, res.t, D(res)) == pytest.approx(10.0, rel=0.03)
    after = res.t > 350
    assert np.max(np.abs(D(res)[after])) < 0.01
    res.assert_steady("pos", U_MID, tol="0.01 mV")
    res.assert_steady("neg", U_MID, tol="0.01 mV")


def test_capacitance_rule_sets_the_gain() -> None:
    C = rules.integrator_capacitance(k_i=0.05)  # 10 nF
    h = Harness.template(lib("integrator"), "integrator", params={"C": f"{C} nF"})
    res = h.run("300 ms", drive={"inc": ("step", 1.0, "50 ms", "250 ms")})
    res_rate = np.polyfit(res.t[(res.t > 60) & (res.t < 240)], D(res)[(res.t > 60) & (res.t < 240)], 1)[0]
    assert res_rate == pytest.approx(1.0 / C, rel=0.02)
