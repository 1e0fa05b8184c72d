"""The MuJoCo engine (sns_compiler.body.mujoco_world) against PyBullet's BodyWorld and by hand.

Skipped when the optional ``mujoco`` package is missing (``pip install 'sns-compiler[mujoco]'``).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from sns_compiler.body.mapping import load_mapping  # noqa: E402
from sns_compiler.body.mujoco_world import (  # noqa: E402
    MujocoBody,
    MujocoSettings,
    MujocoWorld,
    euler_from_quaternion,
    principal_frame,
)
from sns_compiler.body.world import BodyWorld, WorldSettings  # noqa: E402
from sns_compiler.errors import SNSError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def mujoco_mapping(mp, **kw):
    """The mapping on the MuJoCo engine, one engine substep (MuJoCo needs no more)."""
    return dataclasses.replace(mp, engine="mujoco", engine_substeps=1, **kw)


def test_mapping_selects_the_engine(mapping, tmp_path):
    assert mapping.engine == "pybullet"
    text = MAPPING.read_text()
    base = MAPPING.parent
    text = text.replace("body: simroach2.urdf", f"body: {base / 'simroach2.urdf'}")
    text = text.replace("import: generated/params.yaml", f"import: {base / 'generated' / 'params.yaml'}")
    good = tmp_path / "mj.yaml"
    good.write_text(text.replace('  physics: "0.5 ms"', '  physics: "0.5 ms"\n  engine: mujoco'))
    mp = load_mapping(good)
    assert mp.engine == "mujoco"
    assert isinstance(mp.world_settings(), MujocoSettings)
    body = mp.build_body()
    assert isinstance(body, MujocoBody) and isinstance(body.world, MujocoWorld)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace('  physics: "0.5 ms"', '  physics: "0.5 ms"\n  engine: bullet3'))
    with pytest.raises(SNSError) as e:
        load_mapping(bad)
    assert "engine" in str(e.value)


def test_same_joints_feet_masses_kinematics_and_mass_matrix(mapping):
    """Joint order and names, feet, mass, spawn height, base pose (PyBullet reports the base in
    its principal-axis frame), foot positions and the joint block of the mass matrix at a bent
    pose equal PyBullet's."""
    pw = BodyWorld(mapping.model, mapping.world_settings())
    mw = MujocoWorld(mapping.model, mujoco_mapping(mapping).world_settings())
    try:
        assert mw.joints == pw.joints == mapping.joints
        assert mw.foot_names == pw.foot_names
        assert mw.n == pw.n == 30
        assert mw.total_mass == pytest.approx(pw.total_mass, rel=1e-12)
        assert mw.spawn_height == pw.spawn_height
        assert mw.foot_radius == pw.foot_radius == 0.05
        for a, b in zip(mw.base_pose(), pw.base_pose()):
            np.testing.assert_allclose(a, b, atol=1e-9)
        q = np.linspace(-0.3, 0.3, mw.n)
        mw.set_joint_positions(q)
        pw.set_joint_positions(q)
        np.testing.assert_allclose(mw.read_joints()[0], q)
        np.testing.assert_allclose(mw.foot_positions(), pw.foot_positions(), atol=1e-9)
        Mp = pw.mass_matrix()
        np.testing.assert_allclose(mw.mass_matrix(), Mp, atol=1e-10 * np.abs(Mp).max())
    finally:
        pw.close()
        mw.close()


def test_euler_and_principal_frame_by_hand():
    import pybullet as pb

    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        expect = pb.getEulerFromQuaternion(q.tolist())
        np.testing.assert_allclose(euler_from_quaternion(q), expect, atol=1e-12)
    # a diagonal inertia rotated by 0.1 rad about y: its principal frame is that rotation
    a = 0.1
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    inertia = R @ np.diag([1.0, 3.0, 4.0]) @ R.T
    np.testing.assert_allclose(principal_frame(inertia), [np.cos(a / 2), 0, np.sin(a / 2), 0], atol=1e-12)


def test_torque_step_gives_the_analytic_initial_acceleration(mapping):
    """Base fixed, no gravity, at rest: one step with τ on one joint gives q̈ = M⁻¹τ, with M
    PyBullet's mass matrix (an independent computation) at the same pose."""
    q = np.linspace(-0.2, 0.2, 30)
    settings = dataclasses.replace(mujoco_mapping(mapping).world_settings(fixed_base=True, base_height=3.0),
                                   gravity=0.0)
    mw = MujocoWorld(mapping.model, settings)
    pw = BodyWorld(mapping.model, WorldSettings(fixed_base=True, base_height=3.0, gravity=0.0))
    try:
        mw.set_joint_positions(q)
        pw.set_joint_positions(q)
        M = pw.mass_matrix()
        for j in (3, 14):  # L1_CTr, L3_ThC3
            mw.set_joint_positions(q)
            tau = np.zeros(30)
            tau[j] = 0.05  # dyn·cm
            mw.apply_torques(tau)
            mw.step()
            qdd = mw.read_joints()[1] / settings.dt
            expect = np.linalg.solve(M, tau)
            np.testing.assert_allclose(qdd, expect, rtol=1e-6, atol=1e-6 * np.abs(expect).max())
            assert abs(expect[j]) > 10.0  # rad/s²: the step is not a null test
    finally:
        mw.close()
        pw.close()


def test_stick_and_release_toggle_the_constraint(mapping):
    body = mujoco_mapping(mapping).build_body()
    mw = body.world
    m, d = mw.mj_model, mw.mj_data
    V = np.full(len(mapping.muscles), mapping.motor_rest)  # mV: muscles at rest hold the body up
    for _ in range(200):  # settle on free feet
        body.step(V)
    i = mw.foot_names.index("L2")
    e, g = int(mw._eq[i]), int(mw._foot_geom[i])
    assert not d.eq_active[e] and m.geom_contype[g] == 1
    assert mw.contact_forces()[i] > 0.0
    anchor = mw.foot_position("L2")
    mw.stick("L2")
    assert d.eq_active[e] and m.geom_contype[g] == 0 and mw.stuck_mask[i] and mw.is_stuck("L2")
    np.testing.assert_allclose(mw.anchor_position("L2"), anchor)
    for _ in range(400):
        body.step(V)
    assert np.linalg.norm(mw.foot_position("L2") - anchor) < 2e-3  # cm: held to 20 µm
    assert mw.contact_forces()[i] == 0.0  # contact off while stuck
    F = mw.constraint_forces()
    assert F[i, 2] > 100.0  # dyn: the constraint carries the foot's load
    assert np.count_nonzero(F[np.arange(6) != i]) == 0
    np.testing.assert_allclose(mw.foot_loads()[i], F[i, 2])
    mw.release("L2")
    assert not d.eq_active[e] and m.geom_contype[g] == 1 and not mw.stuck_mask[i]
    body.step(V)
    assert np.count_nonzero(mw.constraint_forces()) == 0
    assert mw.anchor_position("L2") is None


def test_stick_force_is_capped_per_axis(mapping):
    """Base fixed, no gravity, L1 stuck, a torque on L1_CTr. Below the cap the anchor holds
    (speed 0) and |F| < foot_max_force. Beyond it the anchor slides, and Newton's law on the
    anchor, m_a·a = -F - f, gives its dry friction f: at most the cap on every axis and exactly
    the cap on those whose speed grows (PyBullet's per-axis clamp, plus the anchor's inertia).
    With ``foot_cap=False`` the foot is tied to the world and the force exceeds the cap."""
    base = dataclasses.replace(mujoco_mapping(mapping).world_settings(fixed_base=True), gravity=0.0)
    cap, m_a, dt = base.foot_max_force, base.anchor_mass, base.dt
    j = mapping.joints.index("L1_CTr")
    for torque, capped in ((20.0, True), (2000.0, True), (2000.0, False)):  # dyn·cm
        w = MujocoWorld(mapping.model, dataclasses.replace(base, foot_cap=capped))
        w.stick("L1")
        tau = np.zeros(w.n)
        tau[j] = torque
        slid = 0
        Fmax = 0.0
        for _ in range(12):
            v0 = w.mj_data.qvel[w._anchor_d[0]].copy() if capped else np.zeros(3)
            w.apply_torques(tau)
            w.step()
            F = w.constraint_forces()[0]
            Fmax = max(Fmax, float(np.abs(F).max()))
            if not capped:
                continue
            v1 = w.mj_data.qvel[w._anchor_d[0]].copy()
            f = -F - m_a * (v1 - v0) / dt
            assert np.all(np.abs(f) <= cap * (1 + 1e-6))
            # dry friction lets the anchor speed up only at its limit (it slows to rest over
            # the soft constraint's time constant with |f| <= cap)
            faster = np.abs(v1) > np.abs(v0) + 1e-3  # cm/s
            np.testing.assert_allclose(np.abs(f[faster]), cap, rtol=1e-4)
            slid += int((np.abs(v1) > 1e-3).any())
        print(f"\ntau {torque:g} dyn·cm, capped {capped}: largest |F| {Fmax:.1f} dyn, steps sliding {slid}",
              file=sys.stderr)
        if torque < 100:
            assert slid == 0 and 1.0 < Fmax < cap
        elif capped:
            assert slid >= 10
        else:
            assert Fmax > 2 * cap
        w.close()


def _stand(mp, seconds=1.0):
    """Every foot stuck at the start, muscles at rest voltage: (thorax COM height, loads)."""
    body = mp.build_body()
    w = body.world
    for f in w.foot_names:
        w.stick(f)
    V = np.full(len(mp.muscles), mp.motor_rest)
    for _ in range(int(round(seconds / (mp.dt_physics_ms * 1e-3)))):
        body.step(V)
    z = w.tilt()[2]
    loads = w.foot_loads()
    weight = w.total_mass * w.settings.gravity
    w.close()
    return z, loads, weight


def test_body_stands_within_two_percent_of_pybullet(mapping):
    """Stuck feet, muscles at rest, 1 s: the thorax height within 2 % of PyBullet's at the
    mapping's defaults, and (statics) the feet carry the body's weight."""
    z_pb, loads_pb, _ = _stand(mapping)
    z_mj, loads_mj, weight = _stand(mujoco_mapping(mapping))
    print(f"\nthorax height: PyBullet {z_pb:.5f} cm, MuJoCo {z_mj:.5f} cm; loads PyBullet "
          f"{np.round(loads_pb, 1)}, MuJoCo {np.round(loads_mj, 1)} dyn", file=sys.stderr)
    assert z_mj == pytest.approx(z_pb, rel=0.02)
    assert loads_mj.sum() == pytest.approx(weight, rel=1e-3)
    np.testing.assert_allclose(loads_mj, loads_pb, rtol=0.05)


def test_video_needs_pybullet(mapping, tmp_path):
    from sns_compiler.body.closed_loop import run_closed_loop

    with pytest.raises(SNSError) as e:
        run_closed_loop(None, mujoco_mapping(mapping), 1.0, video=tmp_path / "v.mp4", progress=False)
    assert "PyBullet" in str(e.value) and "--video" in str(e.value)
    assert not (tmp_path / "v.mp4").exists()


def test_hold_link_is_refused(mapping):
    w = MujocoWorld(mapping.model, mujoco_mapping(mapping).world_settings(fixed_base=True, base_height=3.0))
    with pytest.raises(SNSError):
        w.hold_link("L1_tibia")
