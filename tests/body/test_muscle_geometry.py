"""Muscle-path geometry (sns_compiler/body/muscles.py) against hand-derived 3-D cases (issue 15).

A muscle runs from a parent attachment p to a child attachment c that rotates with the joint about
the unit axis a through the joint origin: c(q) = Rodrigues(a, q)·c0. Its length is L = |c(q) − p|
and dL/dq = (c − p)·(a × c)/L. The cases below have attachments off the plane of rotation (z ≠ 0),
where a sign error in one component changes the length.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sns_compiler.body.muscles import _length_and_slope, muscle_lengths

AXIS_Z = np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("q", [0.0, math.pi / 6, -1.0, 2.5])
def test_length_and_slope_about_z(q: float) -> None:
    # c0 = (1, 0, 0.3) about z: c = (cos q, sin q, 0.3); p = (0, 2, 0.5): c − p = (cos q, sin q − 2, −0.2)
    # L² = cos² q + (sin q − 2)² + 0.04 = 5.04 − 4 sin q; a × c = (−sin q, cos q, 0), so
    # (c − p)·(a × c) = −cos q sin q + (sin q − 2) cos q = −2 cos q and dL/dq = −2 cos q / L
    p, c0 = np.array([0.0, 2.0, 0.5]), np.array([1.0, 0.0, 0.3])
    L, s = _length_and_slope(q, p, c0, AXIS_Z)
    want = math.sqrt(5.04 - 4 * math.sin(q))
    assert L == pytest.approx(want, rel=1e-12)
    assert s == pytest.approx(-2 * math.cos(q) / want, rel=1e-12, abs=1e-15)


def test_length_about_x_with_every_component() -> None:
    # about x: c0 = (0.4, 1, 0) -> c = (0.4, cos q, sin q); p = (−1, 0, 3): c − p = (1.4, cos q, sin q − 3)
    # L² = 1.96 + cos² q + sin² q − 6 sin q + 9 = 11.96 − 6 sin q; a × c = (0, −sin q, cos q), so
    # (c − p)·(a × c) = −cos q sin q + (sin q − 3) cos q = −3 cos q
    axis = np.array([1.0, 0.0, 0.0])
    p, c0 = np.array([-1.0, 0.0, 3.0]), np.array([0.4, 1.0, 0.0])
    for q in (0.3, 1.2, -0.7):
        L, s = _length_and_slope(q, p, c0, axis)
        assert L == pytest.approx(math.sqrt(11.96 - 6 * math.sin(q)), rel=1e-12)
        assert s == pytest.approx(-3 * math.cos(q) / L, rel=1e-12)


def test_slope_is_the_derivative_of_the_length() -> None:
    # an oblique axis, checked against a central difference of the length itself
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    p, c0 = np.array([0.3, -0.8, 1.1]), np.array([0.9, 0.2, -0.4])
    for q in (-1.0, 0.1, 0.8):
        h = 1e-6
        lp, _ = _length_and_slope(q + h, p, c0, axis)
        lm, _ = _length_and_slope(q - h, p, c0, axis)
        _, s = _length_and_slope(q, p, c0, axis)
        assert s == pytest.approx((lp - lm) / (2 * h), rel=1e-6)


def test_muscle_lengths_fills_each_muscle_from_its_joint() -> None:
    # two muscles on joints 1 and 0 of q = (π/6, −1): each must read its own joint's angle
    q = np.array([math.pi / 6, -1.0])
    joint = np.array([1, 0], dtype=np.int64)
    pr = np.array([[0.0, 2.0, 0.5], [0.0, 2.0, 0.5]])
    cr0 = np.array([[1.0, 0.0, 0.3], [1.0, 0.0, 0.3]])
    axis = np.array([AXIS_Z, AXIS_Z])
    length, dldq = np.zeros(2), np.zeros(2)
    muscle_lengths(q, joint, pr, cr0, axis, length, dldq)
    want = [math.sqrt(5.04 - 4 * math.sin(-1.0)), math.sqrt(5.04 - 4 * math.sin(math.pi / 6))]
    np.testing.assert_allclose(length, want, rtol=1e-12)
    np.testing.assert_allclose(dldq, [-2 * math.cos(-1.0) / want[0], -2 * math.cos(math.pi / 6) / want[1]])


def test_short_muscle_and_zero_length() -> None:
    # a muscle shorter than one length unit: c0 = (0.5, 0, 0) about z, p = (0, 0.6, 0):
    # L² = 0.25 cos² q + (0.5 sin q − 0.6)² = 0.61 − 0.6 sin q, (c − p)·(a × c) = −0.3 cos q
    p, c0 = np.array([0.0, 0.6, 0.0]), np.array([0.5, 0.0, 0.0])
    L, s = _length_and_slope(0.5, p, c0, AXIS_Z)
    assert L == pytest.approx(math.sqrt(0.61 - 0.6 * math.sin(0.5)), rel=1e-12) and L < 1
    assert s == pytest.approx(-0.3 * math.cos(0.5) / L, rel=1e-12)
    # attachments that coincide (c = p exactly at q = 0: cos 0 = 1, sin 0 = 0): length 0 and, by
    # convention (the direction is undefined), slope 0
    L, s = _length_and_slope(0.0, np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), AXIS_Z)
    assert (L, s) == (0.0, 0.0)


def test_body_torques_is_the_three_steps_in_order() -> None:
    """body_torques fuses muscle_step, passive_step and apply_damper (its docstring); called on the
    same inputs the three must give the same torques, states and damper energy. Every row and
    element differs, so a swapped index shows; the damper is checked against numpy's D @ qd."""
    from sns_compiler.body.muscles import (
        JointTorques,
        MuscleParams,
        MuscleState,
        PassiveParams,
        apply_damper,
        body_torques,
        muscle_step,
        passive_step,
    )

    rng = np.random.default_rng(15)
    n, nm, npas = 3, 4, 2
    q, qd = rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)
    V = rng.uniform(-70, -20, nm)
    dt = 5e-4
    m_joint, p_joint = np.array([0, 2, 1, 2], dtype=np.int64), np.array([1, 0], dtype=np.int64)
    m_pr, m_cr0 = rng.uniform(-1, 1, (nm, 3)), rng.uniform(-1, 1, (nm, 3))
    p_pr, p_cr0 = rng.uniform(-1, 1, (npas, 3)), rng.uniform(-1, 1, (npas, 3))
    m_axis = rng.normal(size=(nm, 3))
    m_axis /= np.linalg.norm(m_axis, axis=1)[:, None]
    p_axis = rng.normal(size=(npas, 3))
    p_axis /= np.linalg.norm(p_axis, axis=1)[:, None]
    # k_se, k_pe, b, l_width, T_max, S_m, x_off, y_off, L_rest
    lo = np.array([50, 5, 1, 0.5, 100, 0.1, -50, -5, 0.5])[:, None]
    m_par = lo * rng.uniform(1.0, 2.0, (9, nm))
    m_state = np.zeros((6, nm))
    m_state[0] = rng.uniform(0, 50, nm)  # internal tension T
    p_par = np.array([[30.0, 40.0], [0.2, 0.5], [0.6, 0.9]])  # k_pass, c_pass, x_rest
    D = rng.uniform(-0.5, 1.0, (n, n))

    st1, tens1, c1 = m_state.copy(), np.zeros(npas), np.zeros(n)
    tm, tp, td, tau = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    mus = MuscleParams(m_joint, m_pr, m_cr0, m_axis, *m_par)
    pas = PassiveParams(p_joint, p_pr, p_cr0, p_axis, *p_par)
    jt = JointTorques(tm, tp, td, tau, c1, D)
    energy = body_torques(q, qd, V, dt, mus, MuscleState(*st1), pas, tens1, jt)

    st2, tens2, c2 = m_state.copy(), np.zeros(npas), np.zeros(n)
    t_m, t_p, t_d = np.zeros(n), np.zeros(n), np.zeros(n)
    muscle_step(q, qd, V, dt, mus, MuscleState(*st2), t_m)
    passive_step(q, qd, pas, t_p, c2, tens2)
    apply_damper(D, qd, t_d)
    np.testing.assert_allclose(t_d, -(D @ qd), rtol=1e-12)
    np.testing.assert_allclose(tm, t_m, rtol=1e-12)
    np.testing.assert_allclose(td, t_d, rtol=1e-12)
    np.testing.assert_allclose(tp, t_p + t_d, rtol=1e-12)
    np.testing.assert_allclose(tau, t_m + t_p + t_d, rtol=1e-12)
    np.testing.assert_allclose(st1, st2, rtol=1e-12)
    np.testing.assert_allclose(tens1, tens2, rtol=1e-12)
    np.testing.assert_allclose(c1, c2, rtol=1e-12)
    assert energy == pytest.approx(-float(np.dot(t_d, qd)) * dt, rel=1e-12)
    assert np.all(st1[1] >= 0) and np.any(st1[1] > 0)  # tensions clipped at 0, and some muscle pulls


def test_elastic_energy_by_hand() -> None:
    """T²/(2k_se) + k_pe·(Δx − T/k_se)²/2 per muscle, Δx = length − L_rest. By hand:
    k_se 100, k_pe 10, T 20, Δx 0.5: x_se = 0.2, 0.5·100·0.04 + 0.5·10·0.3² = 2 + 0.45 = 2.45;
    k_se 50, k_pe 20, T 10, Δx −0.1: x_se = 0.2, 0.5·50·0.04 + 0.5·20·(−0.3)² = 1 + 0.9 = 1.9."""
    from sns_compiler.body.muscles import MuscleSet

    params = dict(
        k_se=[100.0, 50.0], k_pe=[10.0, 20.0], b=[1.0, 1.0], l_width=[1.0, 1.0], T_max=[1.0, 1.0],
        S_m=[0.1, 0.1], x_off=[-40.0, -40.0], y_off=[0.0, 0.0], L_rest=[1.0, 1.0],
    )  # fmt: skip
    ms = MuscleSet(["m1", "m2"], [0, 0], np.zeros((2, 3)), np.ones((2, 3)), np.tile(AXIS_Z, (2, 1)), **params)
    ms.T[:] = [20.0, 10.0]
    ms.length[:] = [1.5, 0.9]
    assert ms.elastic_energy() == pytest.approx(2.45 + 1.9, rel=1e-12)
