"""Test rigs of issue 4 §5 on the SimRoach2 body in PyBullet (no network needed).

Figures are printed (run with ``-s`` to see them); asserts never depend on timing.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.mapping import load_mapping
from sns_compiler.body.muscles import isometric_tension, stimulus_tension

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"


@pytest.fixture(scope="module")
def mapping():
    """The shipped mapping on PyBullet: these rigs check the muscle, spring and damper code
    (the kernel's damper) on the PyBullet engine; their MuJoCo twins are in
    tests/body/test_mujoco_world.py."""
    return load_mapping(MAPPING).on_engine("pybullet")


def _rest(mapping):
    return np.full(len(mapping.muscles), mapping.motor_rest)


@pytest.mark.parametrize("q_hold", [0.0, 0.15])
def test_single_joint_isometric_step(mapping, q_hold):
    """Thorax fixed, the joint's parent and child held: a motor-neuron step from -60 to -40 mV
    gives T(t) = T_ss·(1 - exp(-t/τ)) with T_ss = k_se/(k_se + k_pe)·(k_pe·Δx + A) and
    τ = b/(k_se + k_pe)."""
    body = mapping.build_body(fixed_base=True, base_height=3.0)
    w = body.world
    try:
        joint = "L2_CTr"
        ji = w.joints.index(joint)
        q0 = np.zeros(w.n)
        q0[ji] = q_hold
        w.set_joint_positions(q0)
        J = mapping.model.joints[joint]
        w.hold_link(J.parent)
        w.hold_link(J.child)
        m = [k for k, mu in enumerate(mapping.muscles) if mu.name == f"{joint}.extensor"][0]
        ms = body.muscles
        V = _rest(mapping)
        # settle at rest first (passive tension only), then the step
        for _ in range(300):
            body.step(V)
        T_before = ms.T[m]
        V[m] = -40.0
        dt = w.settings.dt
        tau_T = ms.b[m] / (ms.k_se[m] + ms.k_pe[m])
        ts, Ts, dxs = [], [], []
        for k in range(1, 301):
            body.step(V)
            ts.append(k * dt)
            Ts.append(ms.T[m])
            dxs.append(ms.length[m] - ms.L_rest[m])
        dx = float(np.mean(dxs))
        assert np.ptp(dxs) < 1e-6  # the joint is held (cm)
        T_ce = stimulus_tension(-40.0, ms.T_max[m], ms.S_m[m], ms.x_off[m], ms.y_off[m])
        A = max(0.0, 1 - dx**2 / ms.l_width[m] ** 2) * T_ce
        T_ss = isometric_tension(ms.k_se[m], ms.k_pe[m], dx, A)
        T_ss0 = T_before
        expect = T_ss + (T_ss0 - T_ss) * np.exp(-np.array(ts) / tau_T)
        assert np.allclose(Ts, expect, rtol=1e-3, atol=1e-6 * T_ss)
        assert Ts[-1] == pytest.approx(T_ss, rel=1e-3)
        # time constant from the data: the first sample past 63.2 % of the rise
        frac = (np.array(Ts) - T_ss0) / (T_ss - T_ss0)
        k63 = int(np.argmax(frac >= 1 - math.exp(-1)))
        assert abs(ts[k63] - tau_T) <= dt
        # the joint torque of that muscle is -T·dL/dq (moment arm from the geometry)
        assert ms.tension[m] * abs(ms.dldq[m]) > 0
        print(f"\n  isometric {joint} at q={q_hold}: Δx = {dx * 1e4:.2f} µm, T_ss = "
              f"{T_ss * 1e-5 * 1e3:.3f} mN (analytic) vs {Ts[-1] * 1e-2:.3f} mN; τ = "
              f"{tau_T * 1e3:.4f} ms, measured 63 % at {ts[k63] * 1e3:.2f} ms")
    finally:
        w.close()


def _stand(mapping, seconds=0.5):
    body = mapping.build_body()
    w = body.world
    for f in w.foot_names:
        w.stick(f)
    V = _rest(mapping)
    for _ in range(int(round(seconds / w.settings.dt))):
        body.step(V)
    return body, V


def test_passive_stance(mapping):
    """Zero activation and sticky feet: the body stands on its passive springs (paper §2.5.2)
    and the feet carry its weight."""
    body, _ = _stand(mapping)
    w = body.world
    try:
        weight = w.total_mass * w.settings.gravity
        loads = w.foot_loads()
        pos, orn = w.base_pose()
        # height of the thorax centre (the base link frame origin)
        com_off = mapping.model.links[mapping.model.root].com
        import pybullet as pb

        R = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        thorax = pos - R @ com_off
        roll, pitch, _ = pb.getEulerFromQuaternion(orn)
        v, _ = w.base_velocity()
        print(f"\n  passive stance: thorax centre at {thorax[2]:.4f} cm (rest design 1.20), "
              f"COM {pos[2]:.4f} cm; roll {math.degrees(roll):.3f}°, pitch "
              f"{math.degrees(pitch):.3f}°; loads/W = {np.round(loads / weight, 3)}, "
              f"sum/W = {loads.sum() / weight:.4f}")
        assert loads.sum() == pytest.approx(weight, rel=5e-3)
        assert 0.9 < thorax[2] < 1.25
        assert abs(roll) < math.radians(2) and abs(pitch) < math.radians(5)
        assert np.linalg.norm(v) < 0.05  # cm/s: settled
        assert (loads > 0).all()
    finally:
        w.close()


def test_stuck_foot_carries_weight_and_releases(mapping):
    body, V = _stand(mapping, 0.3)
    w = body.world
    try:
        weight = w.total_mass * w.settings.gravity
        i = w.foot_names.index("L2")
        share = w.foot_loads()[i] / weight
        assert w.is_stuck("L2")
        # the constraint carries (most of) it; the rest presses the sphere onto the ground
        assert abs(w.constraint_forces()[i, 2]) > 0.5 * w.foot_loads()[i]
        assert share > 0.1
        w.release("L2")
        assert not w.is_stuck("L2") and np.all(w.constraint_forces()[i] == 0)
        for _ in range(2000):
            body.step(V)
        # released but still on the ground: its share moved to the ground contact
        assert w.contact_forces()[i] > 0.05 * weight
        assert w.foot_loads().sum() == pytest.approx(weight, rel=2e-2)
        z0 = w.foot_positions()[i, 2]
        # command levation: CTr extensor of L2 (positive torque = levation)
        m = [k for k, mu in enumerate(body.muscles.names) if mu == "L2_CTr.extensor"][0]
        V[m] = -50.0
        for _ in range(3000):
            body.step(V)
        z1 = w.foot_positions()[i, 2]
        print(f"\n  foot L2: share {share:.3f} W while stuck; after release and CTr levation "
              f"the tarsus rose {(z1 - z0) * 1e4:.0f} µm; others carry "
              f"{w.foot_loads().sum() / weight:.4f} W")
        assert z1 - z0 > 0.02
        assert w.contact_forces()[i] == 0.0
        assert w.foot_loads().sum() == pytest.approx(weight, rel=3e-2)
    finally:
        w.close()


def test_deterministic(mapping):
    runs = []
    for _ in range(2):
        body, _ = _stand(mapping, 0.05)
        runs.append((body.world.read_joints()[0].copy(), body.muscles.T.copy()))
        body.world.close()
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.slow
def test_ten_seconds_zero_activation_energy(mapping):
    """10 s with zero activation and sticky feet: nothing explodes, and the total energy
    (kinetic + gravity + passive springs + muscle springs) only falls, by what the damping
    removes; once settled it stays constant.

    One engine step per physics step: with engine substeps the spring torques are held over
    two engine steps, an explicit-coupling error that returns about 2 % of the damper's
    dissipation over the settling (measured), which would blur this identity of the muscle,
    spring and damper code."""
    import dataclasses

    mapping = dataclasses.replace(mapping, engine_substeps=1)
    body = mapping.build_body()
    body.track_dissipation = True
    w = body.world
    try:
        for f in w.foot_names:
            w.stick(f)
        V = _rest(mapping)
        dt = w.settings.dt
        n = int(round(10.0 / dt))
        every = int(round(0.01 / dt))
        E, D, t = [], [], []
        for k in range(n + 1):
            if k % every == 0:
                ke, pe = w.mechanical_energy()
                e = ke + pe + body.passive.energy(w.q) + body.muscles.elastic_energy()
                E.append(e)
                D.append(body.dissipated)
                t.append(k * dt)
            body.step(V)
        E, D = np.array(E), np.array(D)
        mgh = w.total_mass * w.settings.gravity * 1.2
        loss = E[0] - E
        assert np.isfinite(E).all()
        assert (E - E[0]).max() < 1e-4 * mgh  # never gains energy
        assert abs(E[-1] - E[len(E) // 2]) < 1e-5 * mgh  # no drift once settled (5-10 s)
        # what was lost is what the passive damper dissipated, plus a little (muscle b,
        # constraint stabilisation), never less
        assert 0.0 <= loss[-1] - D[-1] < 0.02 * loss[-1]
        pos, _ = w.base_pose()
        assert 0.8 < pos[2] < 1.3
        print(f"\n  10 s zero activation: COM height {pos[2]:.4f} cm; energy lost "
              f"{loss[-1]:.4f} erg ({loss[-1] / mgh * 100:.3f} % of m·g·h), of which the passive "
              f"damper dissipated {D[-1]:.4f} erg; drift over the last 5 s "
              f"{E[-1] - E[len(E) // 2]:.2e} erg")
    finally:
        w.close()
