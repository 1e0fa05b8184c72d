"""Muscle and passive-element kernels against hand-derived values (SimRoach2 eqs. 1-4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sns_compiler.body.muscles import (
    MuscleSet,
    PassiveSet,
    _length_and_slope,
    implicit_damper_matrix,
    isometric_tension,
    muscle_lengths,
    stimulus_tension,
    y_off_for_rest,
)

# paper values in CGS: 45 N/m = 4.5e4 dyn/cm, 11.24 N/m = 1.124e4 dyn/cm, 0.1 N*s/m = 100 dyn*s/cm
K_SE, K_PE, B = 4.5e4, 1.124e4, 100.0
A_ARM, R_ARM = 0.3, 0.06  # cm


def planar(sign=1.0):
    """Extensor-like geometry in the x-y plane about +z: parent point at a·m, child at r·e."""
    axis = np.array([0.0, 0.0, 1.0])
    e = np.array([1.0, 0.0, 0.0])
    m = np.cross(axis, e)  # +y
    return sign * A_ARM * m, R_ARM * e, axis


def one_muscle(T_max=5000.0, S_m=0.4, x_off=-50.0, V_rest=-60.0, L_rest=None, l_width=0.1):
    pr, cr0, axis = planar()
    L0 = math.hypot(A_ARM, R_ARM)
    return MuscleSet(["m"], [0], [pr], [cr0], [axis], k_se=[K_SE], k_pe=[K_PE], b=[B],
                     l_width=[l_width], T_max=[T_max], S_m=[S_m], x_off=[x_off],
                     y_off=[y_off_for_rest(T_max, S_m, x_off, V_rest)],
                     L_rest=[L0 if L_rest is None else L_rest])


@pytest.mark.parametrize("q", [-0.7, -0.2, 0.0, 0.3, 1.1])
def test_length_and_moment_arm_law_of_cosines(q):
    # |R(q) r e - a m|² = a² + r² - 2 a r sin q ;  dL/dq = -a r cos q / L
    pr, cr0, axis = planar()
    L, s = _length_and_slope(q, pr, cr0, axis)
    L_exp = math.sqrt(A_ARM**2 + R_ARM**2 - 2 * A_ARM * R_ARM * math.sin(q))
    assert L == pytest.approx(L_exp, rel=1e-13)
    assert s == pytest.approx(-A_ARM * R_ARM * math.cos(q) / L_exp, rel=1e-12)


def test_slope_matches_finite_difference_3d():
    rng = np.random.default_rng(3)
    for _ in range(20):
        pr, cr0 = rng.normal(size=3), rng.normal(size=3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q = rng.uniform(-2, 2)
        h = 1e-6
        Lp, _ = _length_and_slope(q + h, pr, cr0, axis)
        Lm, _ = _length_and_slope(q - h, pr, cr0, axis)
        _, s = _length_and_slope(q, pr, cr0, axis)
        assert s == pytest.approx((Lp - Lm) / (2 * h), rel=1e-6, abs=1e-9)


def test_stimulus_tension_sigmoid_and_rest_offset():
    T_max, S_m, x_off = 100.0, 0.4, -50.0
    y = y_off_for_rest(T_max, S_m, x_off, -60.0)
    assert y == pytest.approx(-100.0 / (1 + math.exp(4.0)))
    assert stimulus_tension(-60.0, T_max, S_m, x_off, y) == pytest.approx(0.0, abs=1e-12)
    assert stimulus_tension(-50.0, T_max, S_m, x_off, y) == pytest.approx(50.0 + y)
    assert stimulus_tension(-70.0, T_max, S_m, x_off, y) == 0.0  # clipped at 0
    assert stimulus_tension(0.0, T_max, S_m, x_off, y) == pytest.approx(100.0 + y, rel=1e-8)


@pytest.mark.parametrize("dt", [1e-5, 1e-4, 1e-3, 2e-2])
def test_isometric_step_response_is_exact(dt):
    """Voltage step at constant length: T(t) = T_ss·(1 - exp(-t/τ)), τ = b/(k_se + k_pe),
    T_ss = k_se/(k_se + k_pe)·(k_pe·Δx + A); exact at any dt (the exponential update)."""
    ms = one_muscle()
    q = np.array([0.0])
    qd = np.array([0.0])
    V = np.array([-40.0])
    tau_T = B / (K_SE + K_PE)
    A = stimulus_tension(-40.0, ms.T_max[0], ms.S_m[0], ms.x_off[0], ms.y_off[0])
    T_ss = isometric_tension(K_SE, K_PE, 0.0, A)
    tau = np.zeros(1)
    n = max(1, int(round(5 * tau_T / dt)))
    for k in range(1, n + 1):
        ms.step(q, qd, V, dt, tau)
        expect = T_ss * (1 - math.exp(-k * dt / tau_T))
        assert ms.tension[0] == pytest.approx(expect, rel=1e-10)
    assert np.isfinite(ms.T).all()


def test_isometric_tension_with_stretch_and_length_tension():
    """Held stretched by Δx: T_ss = k_se/(k_se+k_pe)·(k_pe·Δx + (1 - Δx²/l_w²)·T_ce)."""
    L0 = math.hypot(A_ARM, R_ARM)
    q = -0.2  # extensor lengthens for q < 0
    L, s = _length_and_slope(q, *planar())
    dx = L - L0
    ms = one_muscle(L_rest=L0, l_width=0.1)
    T_ce = stimulus_tension(-45.0, ms.T_max[0], ms.S_m[0], ms.x_off[0], ms.y_off[0])
    A = (1 - dx**2 / 0.1**2) * T_ce
    tau = np.zeros(1)
    for _ in range(2000):
        tau[:] = 0.0
        ms.step(np.array([q]), np.array([0.0]), np.array([-45.0]), 1e-4, tau)
    expect = K_SE / (K_SE + K_PE) * (K_PE * dx + A)
    assert ms.tension[0] == pytest.approx(expect, rel=1e-9)
    assert ms.activation[0] == pytest.approx(A, rel=1e-12)
    # torque = -T dL/dq (moment arm from the geometry)
    assert tau[0] == pytest.approx(-expect * s, rel=1e-12)


def test_lengthening_speed_and_damping_term():
    """ẋ = dL/dq·q̇ enters T_ss through b·ẋ (eq. 1)."""
    ms = one_muscle(T_max=0.0)
    ms.y_off[:] = 0.0
    q, qd = np.array([0.0]), np.array([-2.0])
    tau = np.zeros(1)
    for _ in range(5000):
        ms.step(q, qd, np.array([-60.0]), 1e-4, tau)
    xdot = (-A_ARM * R_ARM / math.hypot(A_ARM, R_ARM)) * -2.0
    assert ms.speed[0] == pytest.approx(xdot, rel=1e-12)
    assert ms.tension[0] == pytest.approx(K_SE / (K_SE + K_PE) * B * xdot, rel=1e-9)


def test_output_tension_never_negative():
    ms = one_muscle()
    tau = np.zeros(1)
    ms.step(np.array([0.5]), np.array([0.0]), np.array([-60.0]), 1e-3, tau)  # shortened
    assert ms.T[0] < 0.0
    assert ms.tension[0] == 0.0 and tau[0] == 0.0


def test_passive_spring_and_damper_coefficient():
    pr, cr0, axis = planar(-1.0)  # flexor line
    L0 = math.hypot(A_ARM, R_ARM)
    ps = PassiveSet([0], [pr], [cr0], [axis], k_pass=[2.0e5], c_pass=[3.0e3], x_rest=[L0])
    q = np.array([0.1])
    tau, c = np.zeros(1), np.zeros(1)
    ps.step(q, np.zeros(1), tau, c)
    L, s = _length_and_slope(0.1, pr, cr0, axis)
    assert tau[0] == pytest.approx(-2.0e5 * (L - L0) * s, rel=1e-12)
    assert c[0] == pytest.approx(3.0e3 * s * s, rel=1e-12)
    # small-angle joint stiffness k_pass·r² with r = a·r/L0
    r = A_ARM * R_ARM / L0
    assert tau[0] / 0.1 == pytest.approx(-2.0e5 * r * r, rel=0.06)
    assert ps.energy(q) == pytest.approx(0.5 * 2.0e5 * (L - L0) ** 2)


def test_implicit_damper_never_overshoots():
    """Scalar: D = c·m/(m + dt·c); one step of m·v̇ = -D·v gives v·m/(m + dt·c) > 0."""
    m, dt = 1e-3, 1e-4
    for c in (1e-6, 1.0, 1e3, 1e9):
        D = implicit_damper_matrix(np.array([[m]]), np.array([c]), dt)[0, 0]
        assert D == pytest.approx(c * m / (m + dt * c), rel=1e-12)
        v_next = 1.0 - dt * D / m
        assert 0.0 < v_next <= 1.0
    # matrix case: the damped step equals the backward-Euler solution
    rng = np.random.default_rng(0)
    X = rng.normal(size=(4, 4))
    M = X @ X.T + 4 * np.eye(4)
    c = rng.uniform(0, 1e4, 4)
    v = rng.normal(size=4)
    D = implicit_damper_matrix(M, c, dt)
    v_explicit = v - dt * np.linalg.solve(M, D @ v)
    v_be = np.linalg.solve(M + dt * np.diag(c), M @ v)
    assert np.allclose(v_explicit, v_be, rtol=1e-10, atol=1e-12)


def test_muscle_lengths_helper():
    pr, cr0, axis = planar()
    L, s = np.zeros(1), np.zeros(1)
    muscle_lengths(np.array([0.0]), np.array([0]), pr[None], cr0[None], axis[None], L, s)
    assert L[0] == pytest.approx(math.hypot(A_ARM, R_ARM))
