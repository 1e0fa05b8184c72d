"""Differentiator template: the step response peaks at t* = τfτs·ln(τs/τf)/(τs − τf) within 5 %."""

from __future__ import annotations

import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import Harness, HarnessAssertionError

R = 20.0


def test_structure() -> None:
    h = Harness.template(lib("differentiator"), "differentiator")
    assert set(h.ports) == {"in", "out"}
    assert h.count_neurons() == 4
    assert h.synapse_counts() == {"copy": 2, "exc": 1, "inh": 1}
    g = rules.transmission(k=1, R=R, dE=220)
    assert h.graph.neurons["C"][h.index("fast")] == pytest.approx(5.0 * (1 + g))
    assert h.graph.neurons["C"][h.index("slow")] == pytest.approx(205.0 * (1 + g))
    h.assert_connected()


@pytest.mark.parametrize("tf,ts,k", [(5.0, 205.0, 0.5), (5.0, 55.0, 0.5), (10.0, 60.0, 0.25)])
def test_step_response_peak_time_and_value(tf: float, ts: float, k: float) -> None:
    """Validity: k ≤ 0.5 for τ_s/τ_f ≥ 10; k ≤ 0.25 at τ_s/τ_f = 6 (k = 0.5 there: −5.4 %)."""
    h = Harness.template(
        lib("differentiator"), "differentiator", params={"tau_fast": tf, "tau_slow": ts, "k": k}
    )
    res = h.run("600 ms", drive={"in": ("step", "20 nA", "100 ms")})
    t_star = rules.differentiator_peak_time(tau_fast=tf, tau_slow=ts)
    peak = rules.differentiator_peak(k=k, dU=R, tau_fast=tf, tau_slow=ts)
    res.assert_peak("out", value=peak, tol="7 %", time=t_star, time_tol="5 %", time_from=100)
    # and the pulse decays: back under 5 % of its peak after 4·τ_s
    assert res.value_at("out", 100 + 4 * ts) < 0.05 * peak or 100 + 4 * ts > res.t[-1]


def test_tau_slow_rule_and_ramp_response() -> None:
    ts = rules.differentiator_tau_slow(tau_fast=5, R=R, max_slope=0.1)  # 205 ms
    h = Harness.template(lib("differentiator"), "differentiator", params={"tau_slow": ts})
    res = h.run("2000 ms", drive={"in": ("ramp", "0.01 nA/ms", "0 ms", "2000 ms")})
    # a slow ramp of slope r settles at k·r·(τ_s − τ_f) (small-signal time constants ×(1 + g·a))
    est = 0.5 * 0.01 * (ts - 5)
    assert res.value_at("out", 1900.0) == pytest.approx(est, rel=0.25)


def test_full_gain_violates_the_peak_time() -> None:
    """Validity limit: at k = 1 the subtraction's shared denominator moves the peak > 5 % early."""
    h = Harness.template(lib("differentiator"), "differentiator", params={"k": 1})
    res = h.run("400 ms", drive={"in": ("step", "20 nA", "100 ms")})
    t_star = rules.differentiator_peak_time(tau_fast=5, tau_slow=205)
    with pytest.raises(HarnessAssertionError):
        res.assert_peak("out", time=t_star, time_tol="5 %", time_from=100)
