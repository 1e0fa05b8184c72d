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
    # long enough to see the pulse decay: 4·τ_s after the step at 100 ms, plus a margin
    res = h.run(f"{100 + 4 * ts + 50} ms", drive={"in": ("step", "20 nA", "100 ms")})
    t_star = rules.differentiator_peak_time(tau_fast=tf, tau_slow=ts)
    peak = rules.differentiator_peak(k=k, dU=R, tau_fast=tf, tau_slow=ts)
    res.assert_peak("out", value=peak, tol="7 %", time=t_star, time_tol="5 %", time_from=100)
    # and the pulse decays: k·R·(e^(−t/τs) − e^(−t/τf)) at t = 4·τ_s is ≈ e^(−4) = 1.8 % of k·R, so
    # back under 5 % of its peak
    assert res.t[-1] >= 100 + 4 * ts
    assert res.value_at("out", 100 + 4 * ts) < 0.05 * peak


def test_tau_slow_rule_and_ramp_response() -> None:
    ts = rules.differentiator_tau_slow(tau_fast=5, R=R, max_slope=0.1)  # 205 ms
    h = Harness.template(lib("differentiator"), "differentiator", params={"tau_slow": ts})
    res = h.run("2000 ms", drive={"in": ("ramp", "0.01 nA/ms", "0 ms", "2000 ms")})
    # The linear estimate k·r·(τ_s − τ_f) = 0.5·0.01·200 = 1 mV holds only for small inputs: near R
    # the transmission and the subtraction's shared denominator bend it (0.78 mV at 1900 ms). The
    # reference is therefore the network's own ODEs, written here from the template's parameters
    # and the SNS equations (docs/library.md) and solved by scipy, independently of the compiler and
    # the kernel: C·dU/dt = −G_m·U + Σ g·a(U_pre)·(dE − U), a = clip(U_pre/R, 0, 1), G_m = 1 µS,
    #   copy (k = 1, dE 220):           g = 20/(220 − 20) = 0.1 µS
    #   exc (k = 0.5, dE 220):          g = 10/(220 − 10)
    #   inh (subtraction, dE −40):      g = g_exc·220/40 (equal full-scale inputs cancel)
    #   C = 0.1 nF (input), τ·(G_m + 0.1) for fast and slow, 0.5 nF (out); input current 0.01·t nA
    t_eval = [500.0, 1000.0, 1500.0, 1900.0]
    ref = _differentiator_ode(tau_fast=5.0, tau_slow=ts, k=0.5, t_eval=t_eval)
    for i, t in enumerate(t_eval):
        assert res.value_at("slow", t) == pytest.approx(ref["slow"][i], abs=0.005), t
        assert res.value_at("out", t) == pytest.approx(ref["out"][i], abs=0.005), t
    # and at small inputs the linear estimate is met: 1 mV within 2 % at 500 ms (U_in = 5 mV)
    assert res.value_at("out", 500.0) == pytest.approx(0.5 * 0.01 * (ts - 5), rel=0.02)


def _differentiator_ode(*, tau_fast: float, tau_slow: float, k: float, t_eval: list[float]) -> dict:
    import numpy as np
    from scipy.integrate import solve_ivp

    g_copy = R / (220 - R)
    g_exc = k * R / (220 - k * R)
    g_inh = g_exc * 220 / 40
    C = np.array([0.1, tau_fast * (1 + g_copy), tau_slow * (1 + g_copy), 0.5])

    def act(u: float) -> float:
        return min(max(u / R, 0.0), 1.0)

    def rhs(t: float, U: np.ndarray) -> np.ndarray:
        ui, uf, us, uo = U
        return (
            np.array(
                [
                    -ui + 0.01 * t,
                    -uf + g_copy * act(ui) * (220 - uf),
                    -us + g_copy * act(ui) * (220 - us),
                    -uo + g_exc * act(uf) * (220 - uo) + g_inh * act(us) * (-40 - uo),
                ]
            )
            / C
        )

    sol = solve_ivp(
        rhs, (0, max(t_eval)), np.zeros(4), method="LSODA", rtol=1e-9, atol=1e-9, t_eval=t_eval, max_step=1.0
    )
    return {"input": sol.y[0], "fast": sol.y[1], "slow": sol.y[2], "out": sol.y[3]}


def test_full_gain_violates_the_peak_time() -> None:
    """Validity limit: at k = 1 the subtraction's shared denominator moves the peak > 5 % early."""
    h = Harness.template(lib("differentiator"), "differentiator", params={"k": 1})
    res = h.run("400 ms", drive={"in": ("step", "20 nA", "100 ms")})
    t_star = rules.differentiator_peak_time(tau_fast=5, tau_slow=205)
    with pytest.raises(HarnessAssertionError):
        res.assert_peak("out", time=t_star, time_tol="5 %", time_from=100)
