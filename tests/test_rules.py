"""Tests for sns_compiler.rules: worked numbers from docs/equations.md, error paths, and direct
numerical checks of the steady states each rule is designed for."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from sns_compiler import rules as r
from sns_compiler.rules import RuleError

REL = 1e-3

# SNS-Toolbox default NaP sigmoids (relative to rest), §1.2 column 1.
SNST = dict(S_m=0.05, E_m=20.0, S_h=-0.05, E_h=0.0, dE_Na=110.0)
# NSZ-689 course code: E_m = 2R.
NSZ = dict(SNST, E_m=40.0)
# EMAE477 AnimatLab file: slopes ±0.04581 /mV.
EMAE = dict(S_m=0.04581, E_m=20.0, S_h=-0.04581, E_h=0.0, dE_Na=110.0)


def approx(x: float) -> object:
    return pytest.approx(x, rel=REL)


def nap_dudt(U: float, *, G_m: float, G_Na: float, g_syn: float, a: float, dE_syn: float,
             I_app: float = 0.0, p: dict) -> float:  # fmt: skip
    """C·dU/dt of a NaP neuron with h at h∞(U) and one synapse of activation a."""
    m = r.m_inf(U, S_m=p["S_m"], E_m=p["E_m"])
    h = r.h_inf(U, S_h=p["S_h"], E_h=p["E_h"])
    return -G_m * U + g_syn * a * (dE_syn - U) + G_Na * m * h * (p["dE_Na"] - U) + I_app


# ---------------------------------------------------------------------------------------------
# RuleError


def test_rule_error_is_value_error_with_param_and_message():
    with pytest.raises(ValueError) as exc:
        r.transmission(k=3, R=20, dE=40)
    err = exc.value
    assert isinstance(err, RuleError)
    assert err.param == "dE"
    assert str(err) == err.message
    assert "transmission" in err.message and "dE" in err.message
    assert "60" in err.message and "40" in err.message


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "abc", None, True])
def test_non_numbers_rejected(bad):
    with pytest.raises(RuleError) as exc:
        r.transmission(k=1, R=bad, dE=220)
    assert exc.value.param == "R"


# ---------------------------------------------------------------------------------------------
# transmission / addition


def test_transmission_worked_example():
    assert r.transmission(k=1, R=20, dE=220) == approx(0.1)
    # SNS-Toolbox default dE = 40 mV gives 1 µS
    assert r.transmission(k=1, R=20, dE=40) == approx(1.0)
    # k = -1 with dE = -40: g = -20/(-40 + 20) = 1 µS
    assert r.transmission(k=-1, R=20, dE=-40) == approx(1.0)
    # addition preset k=+1, dE=+100 -> 0.25 µS
    assert r.addition(k=1, R=20, dE=100) == approx(0.25)


@pytest.mark.parametrize(
    "k,dE,G_m,I_bias",
    [(1, 220, 1, 0), (2, 194, 1, 0), (0.5, 100, 2.0, 3.0), (-1, -40, 1, 0), (-0.5, -100, 1.5, 2)],
)
def test_transmission_steady_state_is_kR(k, dE, G_m, I_bias):
    R = 20.0
    g = r.transmission(k=k, R=R, dE=dE, G_m=G_m, I_bias=I_bias)
    # pre neuron at U = R -> a = 1; solve G_m·dU/dt = 0 for the post neuron directly
    a = r.synaptic_activation(R, R=R)
    assert a == 1.0
    U = brentq(lambda u: -G_m * u + g * a * (dE - u) + I_bias, -200, 300)
    assert U == pytest.approx(k * R, rel=1e-9)
    assert r.steady_state(I_app=I_bias, G_m=G_m, g=g, a=a, dE=dE) == pytest.approx(k * R)


def test_addition_matches_worked_sub_additive_sum():
    g = r.addition(k=1, R=20, dE=220)
    assert g == approx(0.1)
    a = r.synaptic_activation(np.array([10.0, 10.0]), R=20)
    U = r.steady_state(I_app=0, G_m=1, g=[g, g], a=a, dE=[220, 220])
    assert U == approx(20.0)
    # both inputs full: sub-additive, well below 40 mV
    U_full = r.steady_state(I_app=0, G_m=1, g=[g, g], a=[1, 1], dE=[220, 220])
    assert U_full == approx(44 / 1.2) and U_full < 40


def test_transmission_linearity_numbers():
    # §2.2 [SIM]: 5.37/10.48/15.35/20.00 mV for U_pre = 5/10/15/20 mV
    g = r.transmission(k=1, R=20, dE=220)
    for U_pre, expected in [(5, 5.37), (10, 10.48), (15, 15.35), (20, 20.0)]:
        a = r.synaptic_activation(U_pre, R=20)
        assert r.steady_state(I_app=0, G_m=1, g=g, a=a, dE=220) == pytest.approx(expected, abs=0.01)


@pytest.mark.parametrize(
    "kw,param,fragment",
    [
        (dict(k=3, R=20, dE=40), "dE", "dE > k·R = 60 mV"),
        (dict(k=1, R=20, dE=20), "dE", "dE > k·R"),
        (dict(k=1, R=20, dE=-40), "dE", "dE > k·R"),  # sign mismatch
        (dict(k=-1, R=20, dE=40), "dE", "dE < k·R"),  # sign mismatch
        (dict(k=-2, R=20, dE=-30), "dE", "dE < k·R = -40 mV"),
        (dict(k=0, R=20, dE=220), "k", "non-zero"),
        (dict(k=1, R=0, dE=220), "R", "R must be > 0"),
        (dict(k=1, R=20, dE=220, G_m=0), "G_m", "G_m must be > 0"),
        (dict(k=1, R=20, dE=220, I_bias=20), "I_bias", "I_bias"),
        (dict(k=-1, R=20, dE=-40, I_bias=-25), "I_bias", "I_bias"),
    ],
)
def test_transmission_errors(kw, param, fragment):
    with pytest.raises(RuleError) as exc:
        r.transmission(**kw)
    assert exc.value.param == param
    assert fragment in str(exc.value)
    assert str(exc.value).startswith("transmission:")


def test_addition_errors_name_addition():
    with pytest.raises(RuleError, match=r"^addition: gain k=3 needs dE > k·R = 60 mV") as exc:
        r.addition(k=3, R=20, dE=40)
    assert exc.value.param == "dE"
    assert "I_bias" not in inspect.signature(r.addition).parameters


# ---------------------------------------------------------------------------------------------
# modulation / division


def test_modulation_worked_and_ratio():
    assert r.modulation(c=0.05) == approx(19.0)
    assert r.modulation(c=0.5, G_m=2.0) == approx(2.0)
    for c in (0.05, 0.3, 0.9):
        g = r.modulation(c=c)
        U0 = r.steady_state(I_app=20, G_m=1, g=g, a=0.0, dE=0.0)
        U1 = r.steady_state(I_app=20, G_m=1, g=g, a=1.0, dE=0.0)
        assert U1 / U0 == pytest.approx(c)


def test_modulation_sim_numbers():
    # §2.3 [SIM]: I_app = 20 nA -> 20, 3.48, 1.90, 1.00 mV for U_pre = 0, 5, 10, 20
    g = r.modulation(c=0.05)
    for U_pre, expected in [(0, 20.0), (5, 3.48), (10, 1.90), (20, 1.00)]:
        a = r.synaptic_activation(U_pre, R=20)
        assert r.steady_state(I_app=20, G_m=1, g=g, a=a, dE=0) == pytest.approx(expected, abs=0.01)


@pytest.mark.parametrize("c", [0.0, 1.0, -0.1, 1.5])
def test_modulation_errors(c):
    with pytest.raises(RuleError) as exc:
        r.modulation(c=c)
    assert exc.value.param == "c" and "0 < c < 1" in str(exc.value)
    with pytest.raises(RuleError) as exc:
        r.division_denominator(c=c)
    assert exc.value.param == "c"


def test_modulation_bad_G_m():
    with pytest.raises(RuleError) as exc:
        r.modulation(c=0.5, G_m=-1)
    assert exc.value.param == "G_m"


def test_division_denominator_exact_with_conductance_drive():
    g1 = r.division_numerator(k=1, R=20, dE=40)
    assert g1 == approx(1.0)
    # plain modulation rule reproduces the SNS-Toolbox undershoot (0.67 instead of 0.5)
    g2_naive = r.modulation(c=0.5)
    assert r.division_denominator(c=0.5) == approx(g2_naive)
    U_no = r.steady_state(I_app=0, G_m=1, g=[g1, g2_naive], a=[1, 0], dE=[40, 0])
    U_naive = r.steady_state(I_app=0, G_m=1, g=[g1, g2_naive], a=[1, 1], dE=[40, 0])
    assert U_naive / U_no == pytest.approx(2 / 3)
    # with g_num the ratio is exact
    g2 = r.division_denominator(c=0.5, g_num=g1)
    U_div = r.steady_state(I_app=0, G_m=1, g=[g1, g2], a=[1, 1], dE=[40, 0])
    assert U_div / U_no == pytest.approx(0.5)
    with pytest.raises(RuleError) as exc:
        r.division_denominator(c=0.5, g_num=-1)
    assert exc.value.param == "g_num"
    with pytest.raises(RuleError, match="^division_numerator:"):
        r.division_numerator(k=1, R=20, dE=10)


# ---------------------------------------------------------------------------------------------
# subtraction


def test_subtraction_worked_example():
    assert r.subtraction(g_exc=0.1, dE_exc=220, dE=-40) == approx(0.55)
    assert r.subtraction(g_exc=0.1, dE_exc=220, dE=-40, I_bias=2) == approx(0.6)


def test_subtraction_cancels_and_table():
    g_exc = r.transmission(k=1, R=20, dE=220)
    g_inh = r.subtraction(g_exc=g_exc, dE_exc=220, dE=-40)
    g, dE = [g_exc, g_inh], [220, -40]

    def U3(U1, U2):
        a = r.synaptic_activation(np.array([U1, U2], dtype=float), R=20)
        return r.steady_state(I_app=0, G_m=1, g=g, a=a, dE=dE)

    assert U3(20, 20) == pytest.approx(0.0, abs=1e-12)
    assert U3(10, 10) == pytest.approx(0.0, abs=1e-12)
    assert U3(20, 0) == approx(20.0)
    # §2.5 [SIM] table
    assert U3(20, 10) == pytest.approx(8.0, abs=0.05)
    assert U3(10, 5) == pytest.approx(4.6, abs=0.05)
    # with a bias the equal-input cancellation still holds
    g_inh_b = r.subtraction(g_exc=g_exc, dE_exc=220, dE=-40, I_bias=3)
    assert r.steady_state(I_app=3, G_m=1, g=[g_exc, g_inh_b], a=[1, 1], dE=dE) == pytest.approx(
        0.0, abs=1e-12
    )


@pytest.mark.parametrize(
    "kw,param",
    [
        (dict(g_exc=0.1, dE_exc=220, dE=0), "dE"),
        (dict(g_exc=0.1, dE_exc=220, dE=40), "dE"),
        (dict(g_exc=0, dE_exc=220, dE=-40), "g_exc"),
        (dict(g_exc=0.1, dE_exc=-10, dE=-40), "dE_exc"),
        (dict(g_exc=0.1, dE_exc=220, dE=-40, I_bias=-30), "I_bias"),
    ],
)
def test_subtraction_errors(kw, param):
    with pytest.raises(RuleError) as exc:
        r.subtraction(**kw)
    assert exc.value.param == param
    assert str(exc.value).startswith("subtraction:")


# ---------------------------------------------------------------------------------------------
# shunt / multiplication


def test_shunt_worked_and_zeroes_target():
    assert r.shunt(R=20) == approx(20.0)
    assert r.shunt(R=20, G_m=2, dE=-4) == approx(10.0)
    g = r.shunt(R=20, dE=-1)
    # target with tonic drive R·G_m, shunter at R -> U = 0
    assert r.steady_state(I_app=20, G_m=1, g=g, a=1, dE=-1) == pytest.approx(0.0, abs=1e-12)
    assert r.steady_state(I_app=20, G_m=1, g=g, a=0, dE=-1) == approx(20.0)


def test_multiplication_chain_gates():
    """Control -> (shunt) -> tonically driven interneuron -> (shunt) -> output."""
    R = 20.0
    g_sh = r.shunt(R=R)
    g_in = r.transmission(k=1, R=R, dE=220)

    def out(U_in, U_c):
        a_c = r.synaptic_activation(U_c, R=R)
        U_i = r.steady_state(I_app=R, G_m=1, g=g_sh, a=a_c, dE=-1)
        a_i = r.synaptic_activation(U_i, R=R)
        a_in = r.synaptic_activation(U_in, R=R)
        return r.steady_state(I_app=0, G_m=1, g=[g_in, g_sh], a=[a_in, a_i], dE=[220, -1])

    assert out(20, 20) == approx(20.0)
    assert out(20, 0) < 0.1
    assert out(10, 20) == pytest.approx(10.48, abs=0.01)


@pytest.mark.parametrize(
    "kw,param", [(dict(R=20, dE=0), "dE"), (dict(R=20, dE=1), "dE"), (dict(R=20, dE=-20), "dE"),
                 (dict(R=-1), "R"), (dict(R=20, G_m=0), "G_m")],
)  # fmt: skip
def test_shunt_errors(kw, param):
    with pytest.raises(RuleError) as exc:
        r.shunt(**kw)
    assert exc.value.param == param


# ---------------------------------------------------------------------------------------------
# integrator


def test_integrator_worked():
    assert r.integrator(R=20, dE=-40) == approx(0.5)
    assert r.integrator(R=20, dE=-5) == approx(4.0)  # Szczecinski demo
    assert r.integrator_capacitance(k_i=0.1) == approx(5.0)
    assert r.integrator_capacitance(k_i=0.1, G_m=2) == approx(10.0)
    assert r.integrator_rate(I=0.5, C=5) == approx(0.1)
    assert r.integrator_rate(I=1.24, C=5) == approx(0.248)


def test_integrator_line_attractor_and_difference_rate():
    R, dE, G_m, C, I_in = 20.0, -40.0, 1.0, 5.0, 0.5
    g = r.integrator(R=R, dE=dE, G_m=G_m)

    def rates(U1, U2, I):
        a1, a2 = r.synaptic_activation(U1, R=R), r.synaptic_activation(U2, R=R)
        d1 = (-G_m * U1 + g * a2 * (dE - U1) + R * G_m + I) / C
        d2 = (-G_m * U2 + g * a1 * (dE - U2) + R * G_m) / C
        return d1, d2

    for U1 in np.linspace(0.5, 19.5, 7):
        U2 = dE * (R - U1) / (dE - U1)  # the manifold F = 0
        assert 0 <= U2 <= R
        d1, d2 = rates(U1, U2, 0.0)
        assert d1 == pytest.approx(0, abs=1e-12) and d2 == pytest.approx(0, abs=1e-12)
        d1, d2 = rates(U1, U2, I_in)
        assert d1 - d2 == pytest.approx(r.integrator_rate(I=I_in, C=C))
        # drift of U1 along the manifold (dF = 0 with dU1 - dU2 = I/C) lies between the
        # k_LL and k_UL rates of NSZ-689, reached at the manifold ends U1 = 0 and U1 = R
        w1, w2 = 1 - U2 / dE, 1 - U1 / dE  # dF/dU1 = -w1, dF/dU2 = -w2
        drift1 = (d1 - d2) * w2 / (w1 + w2)
        k_ll = 1 / (C * (2 + g / G_m))
        k_ul = (1 + g / G_m) / (C * (2 + g / G_m))
        assert k_ll * I_in < drift1 < k_ul * I_in
    for U1, k_end in [(0.0, 1 / (C * (2 + g))), (R, (1 + g) / (C * (2 + g)))]:
        U2 = dE * (R - U1) / (dE - U1)
        w1, w2 = 1 - U2 / dE, 1 - U1 / dE
        assert r.integrator_rate(I=I_in, C=C) * w2 / (w1 + w2) == pytest.approx(k_end * I_in)


def test_integrator_errors():
    for kw, param in [
        (dict(R=20, dE=0), "dE"),
        (dict(R=20, dE=40), "dE"),
        (dict(R=0, dE=-40), "R"),
        (dict(R=20, dE=-40, G_m=0), "G_m"),
    ]:
        with pytest.raises(RuleError) as exc:
            r.integrator(**kw)
        assert exc.value.param == param
    with pytest.raises(RuleError) as exc:
        r.integrator_capacitance(k_i=0)
    assert exc.value.param == "k_i"
    with pytest.raises(RuleError) as exc:
        r.integrator_rate(I=1, C=0)
    assert exc.value.param == "C"


# ---------------------------------------------------------------------------------------------
# differentiator


def test_differentiator_tau_slow():
    assert r.differentiator_tau_slow(tau_fast=1, R=20, max_slope=1) == approx(21.0)  # SNST
    assert r.differentiator_tau_slow(tau_fast=5, R=20, max_slope=0.1) == approx(205.0)
    for kw, param in [
        (dict(tau_fast=0, R=20, max_slope=1), "tau_fast"),
        (dict(tau_fast=1, R=-20, max_slope=1), "R"),
        (dict(tau_fast=1, R=20, max_slope=0), "max_slope"),
    ]:
        with pytest.raises(RuleError) as exc:
            r.differentiator_tau_slow(**kw)
        assert exc.value.param == param


@pytest.mark.parametrize("tf,ts", [(5, 55), (1, 21), (5, 205), (2, 2.5)])
def test_differentiator_peak_matches_numeric_max(tf, ts):
    k, dU = 1.5, 20.0

    def resp(t):
        return k * dU * (math.exp(-t / ts) - math.exp(-t / tf))

    res = minimize_scalar(lambda t: -resp(t), bounds=(0, 10 * ts), method="bounded",
                          options={"xatol": 1e-9})  # fmt: skip
    t_star = r.differentiator_peak_time(tau_fast=tf, tau_slow=ts)
    assert t_star == pytest.approx(res.x, rel=1e-4)
    assert r.differentiator_peak(k=k, dU=dU, tau_fast=tf, tau_slow=ts) == pytest.approx(resp(res.x), rel=1e-6)


def test_differentiator_peak_errors():
    for fn in (r.differentiator_peak_time,):
        with pytest.raises(RuleError) as exc:
            fn(tau_fast=5, tau_slow=5)
        assert exc.value.param == "tau_slow"
        with pytest.raises(RuleError) as exc:
            fn(tau_fast=-1, tau_slow=5)
        assert exc.value.param == "tau_fast"
    with pytest.raises(RuleError) as exc:
        r.differentiator_peak(k=1, dU=1, tau_fast=10, tau_slow=5)
    assert exc.value.param == "tau_slow"


# ---------------------------------------------------------------------------------------------
# NaP gating


def test_gating_values():
    assert r.m_inf(20, S_m=0.05, E_m=20) == approx(0.5)
    assert r.h_inf(20, S_h=-0.05, E_h=0) == approx(0.4239)
    U = np.array([-40.0, 0.0, 20.0, 60.0])
    m = r.m_inf(U, S_m=0.05, E_m=20)
    assert isinstance(m, np.ndarray) and m.shape == (4,)
    assert np.all(np.diff(m) > 0)
    assert np.all(np.diff(r.h_inf(U, S_h=-0.05, E_h=0)) < 0)
    # no overflow warnings/NaN far from the midpoint
    assert r.m_inf(-1e5, S_m=0.05, E_m=20) == 0.0
    assert r.tau_h(1e5, tau_h_max=300, S_h=-0.05, E_h=0) == pytest.approx(0.0, abs=1e-12)


def test_tau_h_formula_and_peak():
    tmax, S, E, K = 300.0, -0.05, 0.0, 0.5
    U = np.linspace(-60, 80, 29)
    direct = tmax * r.h_inf(U, S_h=S, E_h=E, K_h=K) * np.sqrt(K * np.exp(S * (E - U)))
    assert np.allclose(r.tau_h(U, tau_h_max=tmax, S_h=S, E_h=E, K_h=K), direct, rtol=1e-12)
    U_peak = E + math.log(K) / S
    assert U_peak == pytest.approx(13.86, abs=0.01)
    assert r.tau_h(U_peak, tau_h_max=tmax, S_h=S, E_h=E) == pytest.approx(150.0)


def test_gating_errors():
    with pytest.raises(RuleError) as exc:
        r.m_inf(0, S_m=0, E_m=20)
    assert exc.value.param == "S_m"
    with pytest.raises(RuleError) as exc:
        r.h_inf(0, S_h=-0.05, E_h=0, K_h=0)
    assert exc.value.param == "K_h"
    with pytest.raises(RuleError) as exc:
        r.tau_h(0, tau_h_max=0, S_h=-0.05, E_h=0)
    assert exc.value.param == "tau_h_max"


# ---------------------------------------------------------------------------------------------
# NaP rest at R and CPG


def test_nap_rest_at_R_three_columns():
    # §1.2 table: the three columns' G_Na are 1.0485, 1.949 and 1.000 µS.  All three reproduce:
    # SNST 1.048507, NSZ-689 (E_m = 40) 1.949322, EMAE477 (slopes ±0.04581) 0.999950.
    assert r.nap_rest_at_R(R=20, G_m=1, **SNST) == approx(1.0485)
    assert r.nap_rest_at_R(R=20, G_m=1, **NSZ) == approx(1.949)
    assert r.nap_rest_at_R(R=20, G_m=1, **EMAE) == approx(1.000)


@pytest.mark.parametrize("p", [SNST, NSZ, EMAE])
def test_nap_rest_at_R_is_equilibrium(p):
    G_Na = r.nap_rest_at_R(R=20, G_m=1, **p)
    assert nap_dudt(20.0, G_m=1, G_Na=G_Na, g_syn=0, a=0, dE_syn=0, p=p) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "kw,param",
    [
        (dict(R=0), "R"),
        (dict(R=120), "R"),
        (dict(G_m=0), "G_m"),
        (dict(S_m=-0.05), "S_m"),
        (dict(S_h=0.05), "S_h"),
        (dict(K_m=0), "K_m"),
        (dict(K_h=-1), "K_h"),
        (dict(dE_Na=-10), "dE_Na"),
    ],
)
def test_nap_rest_at_R_errors(kw, param):
    args = dict(dict(R=20, G_m=1), **SNST)
    args.update(kw)
    with pytest.raises(RuleError) as exc:
        r.nap_rest_at_R(**args)
    assert exc.value.param == param


@pytest.mark.parametrize(
    "delta,expected",
    [(0.01, 0.5167), (-1.0, 0.5499), (0.1, 0.5137), (1.0, 0.4852), (-0.01, 0.5173)],
)
def test_cpg_g_syn_worked(delta, expected):
    G_Na = r.nap_rest_at_R(R=20, G_m=1, **SNST)
    assert r.cpg_g_syn(delta=delta, G_m=1, G_Na=G_Na, dE_syn=-40, **SNST) == approx(expected)
    # same with the rounded table value of G_Na
    assert r.cpg_g_syn(delta=delta, G_m=1, G_Na=1.0485, dE_syn=-40, **SNST) == approx(expected)


def test_cpg_g_syn_course_example():
    # §1.5(b): NSZ-689 sigmoids (E_m = 2R), delta = 0.1 -> 0.4232 µS, delta = -0.1 -> 0.4288 µS
    G_Na = r.nap_rest_at_R(R=20, G_m=1, **NSZ)
    assert r.cpg_g_syn(delta=0.1, G_m=1, G_Na=G_Na, dE_syn=-40, **NSZ) == approx(0.4232)
    assert r.cpg_g_syn(delta=-0.1, G_m=1, G_Na=G_Na, dE_syn=-40, **NSZ) == approx(0.4288)


@pytest.mark.parametrize("delta", [-5.0, -1.0, 0.01, 0.1, 1.0, 5.0])
def test_cpg_g_syn_equilibrium_at_delta(delta):
    G_Na = r.nap_rest_at_R(R=20, G_m=1, **SNST)
    g = r.cpg_g_syn(delta=delta, G_m=1, G_Na=G_Na, dE_syn=-40, **SNST)
    # partner fully active (U = R -> a = 1), own h at h∞(delta)
    a = r.synaptic_activation(20.0, R=20)
    assert nap_dudt(delta, G_m=1, G_Na=G_Na, g_syn=g, a=a, dE_syn=-40, p=SNST) == pytest.approx(
        0.0, abs=1e-12
    )


@pytest.mark.parametrize(
    "kw,param",
    [
        (dict(delta=110.0), "delta"),
        (dict(delta=200.0), "delta"),
        (dict(delta=-40.0), "delta"),
        (dict(delta=-50.0), "delta"),
        (dict(dE_syn=0.0), "dE_syn"),
        (dict(dE_syn=40.0), "dE_syn"),
        (dict(G_Na=-1.0), "G_Na"),
        (dict(delta=100.0), "delta"),  # g_syn <= 0: NaP cannot hold U this high
        (dict(delta=30.0, G_Na=0.0), "delta"),
    ],
)
def test_cpg_g_syn_errors(kw, param):
    args = dict(dict(delta=0.1, G_m=1, G_Na=1.0485, dE_syn=-40), **SNST)
    args.update(kw)
    with pytest.raises(RuleError) as exc:
        r.cpg_g_syn(**args)
    assert exc.value.param == param
    assert str(exc.value).startswith("cpg_g_syn:")


# ---------------------------------------------------------------------------------------------
# angle -> current


def test_angle_to_current():
    A, B = r.angle_to_current(theta_min=0.5, theta_max=2.5, R=20)
    assert A == approx(10.0) and B == approx(-5.0)
    assert r.angle_to_current_A(theta_min=0.5, theta_max=2.5, R=20) == approx(10.0)
    assert r.angle_to_current_B(theta_min=0.5, theta_max=2.5, R=20) == approx(-5.0)
    # maps the range onto [0, R] at steady state: U = I/G_m
    G_m = 2.0
    A, B = r.angle_to_current(theta_min=-0.3, theta_max=0.9, R=20, G_m=G_m)
    assert (A * -0.3 + B) / G_m == pytest.approx(0.0, abs=1e-12)
    assert (A * 0.9 + B) / G_m == approx(20.0)
    for kw, param in [
        (dict(theta_min=1, theta_max=1, R=20), "theta_max"),
        (dict(theta_min=2, theta_max=1, R=20), "theta_max"),
        (dict(theta_min=0, theta_max=1, R=0), "R"),
    ]:
        with pytest.raises(RuleError) as exc:
            r.angle_to_current(**kw)
        assert exc.value.param == param


# ---------------------------------------------------------------------------------------------
# steady_state helper


def test_steady_state_errors():
    with pytest.raises(RuleError) as exc:
        r.steady_state(I_app=0, G_m=1, g=[-1], a=[1], dE=[10])
    assert exc.value.param == "g"
    with pytest.raises(RuleError) as exc:
        r.steady_state(I_app=0, G_m=1, g=[1], a=[1.5], dE=[10])
    assert exc.value.param == "a"
    with pytest.raises(RuleError) as exc:
        r.steady_state(I_app=0, G_m=1, g=[1, 2], a=[1, 1, 1], dE=[10])
    assert exc.value.param == "g"
    with pytest.raises(RuleError) as exc:
        r.steady_state(I_app=0, G_m=0, g=[1], a=[1], dE=[10])
    assert exc.value.param == "G_m"
    assert r.steady_state(I_app=5, G_m=1, g=[], a=[], dE=[]) == approx(5.0)


# ---------------------------------------------------------------------------------------------
# registry


def test_registry_consistency():
    assert set(r.RESULT_DIMS) == set(r.RULES)
    assert "angle_to_current" not in r.RULES
    for name in ("transmission", "modulation", "addition", "subtraction", "shunt", "integrator",
                 "integrator_capacitance", "differentiator_tau_slow", "nap_rest_at_R",
                 "cpg_g_syn"):  # fmt: skip
        assert name in r.RULES
    for name, fn in r.RULES.items():
        assert callable(fn)
        assert fn.__doc__
        assert r.RESULT_DIMS[name] in r.DIMENSIONS
        for pname, param in inspect.signature(fn).parameters.items():
            assert pname in r.ARG_DIMS, (name, pname)
            assert r.ARG_DIMS[pname] in r.DIMENSIONS
            if pname != "U":
                assert param.kind is inspect.Parameter.KEYWORD_ONLY, (name, pname)
    listed = {"dimensionless", "voltage", "current", "time", "conductance", "capacitance",
              "per_voltage", "rate"}  # fmt: skip
    # only max_slope / integrator_rate need a dimension beyond the listed eight
    extra = {k for k, v in r.ARG_DIMS.items() if v not in listed}
    assert extra == {"max_slope"}
    assert {k for k, v in r.RESULT_DIMS.items() if v not in listed} == {"integrator_rate"}


def test_registry_calls_return_floats():
    assert isinstance(r.RULES["transmission"](k=1, R=20, dE=220), float)
    assert isinstance(r.RULES["cpg_g_syn"](delta=0.1, G_m=1, G_Na=1.0485, dE_syn=-40, **SNST),
                      float)  # fmt: skip
    assert isinstance(r.RULES["m_inf"](20.0, S_m=0.05, E_m=20), float)


def test_integrator_mid_is_the_symmetric_point_of_the_line_attractor():
    u = r.integrator_mid(R=20.0, dE=-40.0)
    assert u == pytest.approx(8.990, abs=1e-3)
    # on the manifold R − U1 − U2 + U1·U2/ΔE = 0 with U1 = U2 = u
    assert 20.0 - 2 * u + u * u / -40.0 == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(RuleError, match="dE < 0"):
        r.integrator_mid(R=20.0, dE=5.0)
