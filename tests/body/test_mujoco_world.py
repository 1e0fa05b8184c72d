"""The MuJoCo engine (sns_compiler.body.mujoco_world) against PyBullet's BodyWorld and by hand.

``mujoco`` is a core dependency (SimRoach2's engine); the module is skipped only where it is missing.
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
    """The shipped mapping on PyBullet (its other engine), against which MuJoCo is compared."""
    return load_mapping(MAPPING).on_engine("pybullet")


def mujoco_mapping(mp, **kw):
    """The mapping on the MuJoCo engine with MuJoCo's own defaults (the kernel's damper, hard
    foot constraints: the same model as PyBullet's), one engine substep."""
    return dataclasses.replace(mp.on_engine("mujoco"), **kw)


def test_mapping_selects_the_engine(tmp_path, pybullet_mapping_text):
    shipped = load_mapping(MAPPING)
    assert shipped.engine == "mujoco" and shipped.engine_substeps == 1
    assert (shipped.mujoco["joint_damping"], shipped.mujoco["eq_solimp"]) == ("mujoco", 0.99)
    assert shipped.on_engine("pybullet").engine == "pybullet"
    assert shipped.on_engine("pybullet").engine_substeps == 2
    assert shipped.on_engine("mujoco") is shipped
    text = pybullet_mapping_text
    plain = tmp_path / "pb.yaml"
    plain.write_text(text)
    assert load_mapping(plain).engine == "pybullet"  # the schema's default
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


def test_mujoco_section_reaches_the_settings(mapping, tmp_path, pybullet_mapping_text):
    """``mujoco: {joint_damping: mujoco, foot_solimp: 0.95, timeconst: "4 ms"}`` gives
    MujocoSettings(joint_damping="mujoco", eq_solimp=0.95, timeconst=0.004 s), the other fields
    at their defaults; a foot_solimp outside (0, 1) is refused at its line."""
    text = pybullet_mapping_text.replace('  physics: "0.5 ms"', '  physics: "0.5 ms"\n  engine: mujoco')
    good = tmp_path / "mj.yaml"
    good.write_text(text + '\nmujoco: {joint_damping: mujoco, foot_solimp: 0.95, timeconst: "4 ms"}\n')
    ws = load_mapping(good).world_settings()
    assert (ws.joint_damping, ws.eq_solimp, ws.contact_solimp) == ("mujoco", 0.95, 0.9999)
    assert ws.timeconst == pytest.approx(0.004, rel=1e-12)
    default = tmp_path / "mj0.yaml"
    default.write_text(text)
    ws0 = load_mapping(default).world_settings()
    assert (ws0.joint_damping, ws0.eq_solimp, ws0.timeconst) == ("kernel", 0.9999, 0.002)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\nmujoco: {foot_solimp: 1.5}\n")
    with pytest.raises(SNSError) as e:
        load_mapping(bad)
    d = e.value.diagnostics[0]
    assert "foot_solimp" in d.message and d.loc.line == len(text.splitlines()) + 2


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


def test_video_works_on_mujoco(mapping, tmp_path):
    """A MuJoCo closed loop writes its video (the bench network, 60 ms at 50 fps: 3 frames of
    160x120), headless through PyBullet's TinyRenderer; the frames decode
    and show the body (tests/body/test_video_engines.py compares them with PyBullet's)."""
    from sns_compiler.body.closed_loop import find_ffmpeg, run_closed_loop

    exe = find_ffmpeg()
    if exe is None:
        pytest.skip("no ffmpeg (install imageio-ffmpeg)")
    import sns_compiler as sns

    net = sns.compile_file(ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml")
    video = tmp_path / "v.mp4"
    res = run_closed_loop(net, mujoco_mapping(mapping), 60.0, video=video, video_fps=50,
                          video_size=(160, 120), progress=False)
    assert res.failure is None and res.video == video and video.stat().st_size > 0
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(120, 160, 3) for f in reader]
    assert tuple(meta["size"]) == (160, 120) and len(frames) == 3
    # the dark-brown body over the light ground: many dark pixels below the time label
    dark = (frames[-1][20:].astype(int).sum(axis=2) < 300).sum()
    assert dark > 300


def _link_pose(w, link):
    """(COM position [cm], 3x3 rotation) of a link in either engine."""
    if isinstance(w, MujocoWorld):
        w._kinematics()
        b = w.link_index[link]
        return w.mj_data.xipos[b].copy(), w.mj_data.xmat[b].reshape(3, 3).copy()
    from sns_compiler.body.engine import pb

    li = w.link_index[link]
    if li == -1:
        p, o = pb.getBasePositionAndOrientation(w.body, physicsClientId=w.client)
    else:
        p, o = pb.getLinkState(w.body, li, computeForwardKinematics=1, physicsClientId=w.client)[:2]
    return np.array(p), np.array(pb.getMatrixFromQuaternion(o)).reshape(3, 3)


def test_held_link_stays_put_while_the_body_moves(mapping):
    """Free body 3 cm up, L1's tibia held, the right legs' motor neurons at -45 mV: the body
    hangs and swings from the tibia (the thorax moves 1.5 cm in 0.3 s) while the tibia's COM
    stays within 8.4e-4 cm and its frame turns at most 4.4e-3 (rotation-matrix entries): the
    soft weld's give under the whole body's swinging weight. A stuck foot's force is still read
    from its own rows (the weld's 6 come after them)."""
    body = mujoco_mapping(mapping).build_body(base_height=3.0)
    w = body.world
    try:
        cid = w.hold_link("L1_tibia")
        assert cid == mujoco.mj_name2id(w.mj_model, mujoco.mjtObj.mjOBJ_EQUALITY, "hold_L1_tibia")
        assert w.held == ["L1_tibia"] and w.mj_data.eq_active[cid] == 1
        p0, R0 = _link_pose(w, "L1_tibia")
        b0 = w.base_pose()[0]
        V = np.full(len(mapping.muscles), mapping.motor_rest)
        V[[k for k, mu in enumerate(mapping.muscles) if mu.name.startswith("R")]] = -45.0  # mV
        dp = dr = moved = 0.0
        for _ in range(600):  # 0.3 s
            body.step(V)
            p, R = _link_pose(w, "L1_tibia")
            dp, dr = max(dp, np.abs(p - p0).max()), max(dr, np.abs(R - R0).max())
            moved = max(moved, float(np.linalg.norm(w.base_pose()[0] - b0)))
        print(f"\nheld L1_tibia: COM within {dp:.3g} cm, rotation within {dr:.3g}; thorax moved "
              f"{moved:.3f} cm", file=sys.stderr)
        assert np.isfinite(w.read_joints()[0]).all()
        assert moved > 1.0 and dp < 2e-3 and dr < 1e-2
        # a foot stuck as well: its force comes from its connect rows, not the weld's
        w.stick("R2")
        for _ in range(20):
            body.step(V)
        d = w.mj_data
        rows = [r for r in range(d.ne) if d.efc_id[r] == w.constraints["R2"]]
        assert len(rows) == 3 and d.ne == 9
        f = w.constraint_forces()
        np.testing.assert_array_equal(f[w.foot_names.index("R2")], d.efc_force[rows])
        assert np.count_nonzero(f) == 3
        assert w.hold_link("L1_tibia") == cid and w.held == ["L1_tibia"]  # re-anchored, one weld
    finally:
        w.close()


def test_isometric_rig_holds_the_joint_on_mujoco(mapping):
    """tests/body/test_rigs.py's isometric rig on MuJoCo (base fixed, L2_CTr's parent and child
    held, its extensor's motor neuron stepped from rest to -40 mV): the muscle length stays within
    2e-5 cm (measured 1.6e-5: the welds' give, time constant 2 ms; PyBullet 6e-10) and the
    tension reaches the analytic isometric value within 1e-5 (measured 2e-7)."""
    from sns_compiler.body.muscles import isometric_tension, stimulus_tension

    body = mujoco_mapping(mapping).build_body(fixed_base=True, base_height=3.0)
    w = body.world
    try:
        J = mapping.model.joints["L2_CTr"]
        w.hold_link(J.parent)
        w.hold_link(J.child)
        ms = body.muscles
        m = [k for k, mu in enumerate(mapping.muscles) if mu.name == "L2_CTr.extensor"][0]
        V = np.full(len(mapping.muscles), mapping.motor_rest)
        for _ in range(300):
            body.step(V)
        V[m] = -40.0
        dxs = []
        for _ in range(300):
            body.step(V)
            dxs.append(ms.length[m] - ms.L_rest[m])
        dx = float(np.mean(dxs))
        A = max(0.0, 1 - dx**2 / ms.l_width[m] ** 2) * stimulus_tension(
            -40.0, ms.T_max[m], ms.S_m[m], ms.x_off[m], ms.y_off[m])
        T_ss = isometric_tension(ms.k_se[m], ms.k_pe[m], dx, A)
        print(f"\nisometric L2_CTr on MuJoCo: length within {np.ptp(dxs):.3g} cm, T/T_ss - 1 = "
              f"{ms.T[m] / T_ss - 1:.2e}", file=sys.stderr)
        assert np.ptp(dxs) < 2e-5
        assert ms.T[m] == pytest.approx(T_ss, rel=1e-5)
    finally:
        w.close()


def _one_leg(mp, held: bool):
    """The thorax-held one-leg rig: the body 3 cm up (feet in the air), the thorax held by
    hold_link (or, held False, the base fixed), L1's extensors then flexors at -58 mV in turns of
    100 ms from 50 ms on, the other motor neurons at rest; 0.4 s. Joint angles every 1 ms."""
    body = mp.build_body(base_height=3.0, fixed_base=not held)
    w = body.world
    try:
        if held:
            w.hold_link(mp.model.root)
        L1 = [k for k, mu in enumerate(mp.muscles) if mu.name.startswith("L1_")]
        ext = [k for k in L1 if mp.muscles[k].name.endswith(".extensor")]
        flx = [k for k in L1 if mp.muscles[k].name.endswith(".flexor")]
        V = np.full(len(mp.muscles), mp.motor_rest)
        dt = w.settings.dt
        qs = []
        for k in range(int(round(0.4 / dt))):
            t = k * dt
            V[:] = mp.motor_rest
            if t > 0.05:
                V[ext if int(t // 0.1) % 2 == 0 else flx] = -58.0  # mV
            body.step(V)
            if k % 2 == 1:
                qs.append(w.read_joints()[0].copy())
        return np.array(qs), _link_pose(w, mp.model.root)[0]
    finally:
        w.close()


def test_thorax_held_one_leg_rig_as_on_pybullet(mapping):
    """The thorax-held one-leg rig on both engines. On each, holding the thorax with hold_link
    gives the fixed-base run (joint angles within 1e-6 rad; measured 9e-8 MuJoCo, 7e-10
    PyBullet) with the thorax put (3 cm up within 1e-6 cm); MuJoCo's L1 angles follow
    PyBullet's within 0.005 rad over swings of 0.02-0.15 rad (measured 0.0027, ThC3), the other
    legs within 1e-3 (measured 1.2e-4)."""
    mj = mujoco_mapping(mapping)
    L1 = [i for i, n in enumerate(mapping.joints) if n.startswith("L1_")]
    rest = [i for i in range(len(mapping.joints)) if i not in L1]
    runs = {}
    for name, mp in (("pybullet", mapping), ("mujoco", mj)):
        q_held, thorax = _one_leg(mp, held=True)
        q_fixed, thorax_fixed = _one_leg(mp, held=False)
        d = np.abs(q_held - q_fixed).max()
        print(f"\n{name}: held vs fixed base {d:.2g} rad; thorax {thorax} (fixed {thorax_fixed})",
              file=sys.stderr)
        assert d < 1e-6
        np.testing.assert_allclose(thorax, thorax_fixed, rtol=0, atol=1e-6)
        runs[name] = q_held
    qp, qm = runs["pybullet"], runs["mujoco"]
    diff = np.abs(qm - qp)
    print(f"MuJoCo vs PyBullet L1: max {diff[:, L1].max(axis=0).round(4)} rad, swing "
          f"{np.ptp(qp[:, L1], axis=0).round(3)}; other legs {diff[:, rest].max():.2g}", file=sys.stderr)
    assert np.ptp(qp[:, L1], axis=0).min() > 0.015  # the leg does swing
    assert diff[:, L1].max() < 0.005 and diff[:, rest].max() < 1e-3


# ---- the scripted tripod: MuJoCo at 0.5 ms against its 0.1 ms reference, and both engines ----
def _tripod(mp, tmp):
    """The scripted tripod (10 Hz, straight 0.5 cm strokes solved 0.2 cm below the rest
    height), 3 s from all feet stuck; metrics over t >= 1 s (cm, degrees)."""
    import sns_compiler as sns
    from sns_compiler.body.closed_loop import run_closed_loop
    from sns_compiler.body.scripted_gait import tripod_network

    f = tmp / f"tripod_{mp.engine}_{mp.dt_physics_ms:g}.yaml"
    f.write_text(tripod_network(mp, 10.0, stride=0.5, drop=0.2, duration_ms=3000.0))
    res = run_closed_loop(sns.compile_file(f), mp, 3000.0, stick_at_start=True, progress=False)
    d = res.data
    sel = d["t"] >= 1.0
    pos = d["base_pos"][sel]
    eul = np.degrees([euler_from_quaternion(o) for o in d["base_orn"][sel]])
    return {"failure": res.failure, "height": float(pos[:, 2].mean()), "roll": float(np.abs(eul[:, 0]).max()),
            "pitch_min": float(eul[:, 1].min()), "pitch_max": float(eul[:, 1].max()),
            "distance": float(pos[-1, 0] - pos[0, 0])}


def _reference(mp):
    """The fine-step reference: physics 0.1 ms, neural 0.05 ms, one engine substep (and, for
    PyBullet, 50 solver iterations), as in tests/body/test_fidelity.py."""
    return dataclasses.replace(mp, dt_physics_ms=0.1, dt_neural=0.05, substeps=2, solver_iterations=50,
                               engine_substeps=1)


@pytest.mark.slow
def test_tripod_at_half_a_millisecond_against_the_fine_step_and_pybullet(mapping, tmp_path):
    """Measured (3 s, t >= 1 s; height cm, roll and pitch degrees, distance cm in 2 s):

    | | MuJoCo 0.5 ms | MuJoCo 0.1 ms | PyBullet default | PyBullet 0.1 ms |
    |---|---|---|---|---|
    | height | 0.866 | 0.926 | 0.883 | 0.921 |
    | largest roll | 4.39 | 2.63 | 4.28 | 2.56 |
    | pitch | -14.26…-0.73 | -8.10…-4.52 | -12.28…-1.95 | -8.54…-4.32 |
    | distance | 12.25 | 13.61 | 15.34 | 14.48 |

    Tolerances from these: MuJoCo's two steps within 8 % in height, 2.5° in roll, 7° in the
    pitch extremes, distance 75-125 % (a 0.5 ms step loses as much with PyBullet: 4 % height,
    1.7° roll, 3.7° pitch); the two engines' references within 2 % in height, 0.5° roll, 1°
    pitch, distance 85-115 %."""
    mj = mujoco_mapping(mapping)
    runs = {"MuJoCo 0.5 ms": _tripod(mj, tmp_path), "MuJoCo 0.1 ms": _tripod(_reference(mj), tmp_path),
            "PyBullet default": _tripod(mapping, tmp_path),
            "PyBullet 0.1 ms": _tripod(_reference(mapping), tmp_path)}
    for k, v in runs.items():
        print(f"\n{k:17s} " + ", ".join(f"{a} {b:.3f}" if isinstance(b, float) else f"{a} {b}"
                                         for a, b in v.items()), file=sys.stderr)
    assert all(v["failure"] is None for v in runs.values())
    for a, b, h, r, p, lo, hi in (("MuJoCo 0.5 ms", "MuJoCo 0.1 ms", 0.08, 2.5, 7.0, 0.75, 1.25),
                                  ("MuJoCo 0.1 ms", "PyBullet 0.1 ms", 0.02, 0.5, 1.0, 0.85, 1.15)):
        x, ref = runs[a], runs[b]
        assert x["height"] == pytest.approx(ref["height"], rel=h)
        assert abs(x["roll"] - ref["roll"]) <= r
        assert abs(x["pitch_min"] - ref["pitch_min"]) <= p
        assert abs(x["pitch_max"] - ref["pitch_max"]) <= p
        assert lo * ref["distance"] <= x["distance"] <= hi * ref["distance"]


@pytest.mark.slow
def test_fast_settings_at_one_millisecond_against_their_fine_step(mapping, tmp_path):
    """MuJoCo's own implicit joint damping and soft foot constraints (the only settings that
    stand at 1 ms: with the kernel's damper, or near-hard foot constraints, 1 ms diverges) at
    1 ms against the same settings at 0.1 ms. Measured (3 s, t >= 1 s): height 0.923 vs 0.932 cm,
    largest roll 1.91 vs 1.83°, pitch -6.49…-4.81 vs -6.90…-4.87°, distance 12.63 vs 13.04 cm.
    Tolerances: height 2 %, roll 0.5°, pitch 1°, distance 90-110 %."""
    fast = {"joint_damping": "mujoco", "eq_solimp": 0.95}

    def with_fast(mp):
        orig = mp.world_settings
        mp.world_settings = lambda fixed_base=False, base_height=None: dataclasses.replace(
            orig(fixed_base, base_height), **fast)
        return mp

    one = with_fast(mujoco_mapping(mapping, dt_physics_ms=1.0, substeps=10))
    ref = with_fast(_reference(mujoco_mapping(mapping)))
    x, r = _tripod(one, tmp_path), _tripod(ref, tmp_path)
    print(f"\n1 ms   {x}\n0.1 ms {r}", file=sys.stderr)
    assert x["failure"] is None and r["failure"] is None
    assert x["height"] == pytest.approx(r["height"], rel=0.02)
    assert abs(x["roll"] - r["roll"]) <= 0.5
    assert abs(x["pitch_min"] - r["pitch_min"]) <= 1.0 and abs(x["pitch_max"] - r["pitch_max"]) <= 1.0
    assert 0.9 * r["distance"] <= x["distance"] <= 1.1 * r["distance"]


def test_a_diverging_state_stays_non_finite(mapping, tmp_path, monkeypatch, capfd):
    """At 1 ms with the kernel's damper and near-hard foot constraints the stand diverges
    (docs/closed-loop.md); the state must then turn non-finite, as the closed loop's check
    expects, instead of MuJoCo silently resetting it to the initial pose. MuJoCo's warning goes
    to standard error, not into a MUJOCO_LOG.TXT in the working directory."""
    monkeypatch.chdir(tmp_path)
    mp = mujoco_mapping(mapping, dt_physics_ms=1.0, substeps=10)
    body = mp.build_body()
    w = body.world
    for f in w.foot_names:
        w.stick(f)
    V = np.full(len(mp.muscles), mp.motor_rest)
    finite = True
    for _ in range(1000):
        body.step(V)
        q, _ = w.read_joints()
        if not np.isfinite(q).all():
            finite = False
            break
    assert not finite
    assert not np.isfinite(w.tilt()).all()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "mujoco: " in capfd.readouterr().err


def test_foot_forces_against_mujocos_own_contact_force(mapping):
    """The compiled foot-force readers (``_floor_forces``, ``_stick_forces``) against MuJoCo's
    own ``mj_contactForce`` (the normal component of each floor contact, summed per foot) and
    the stick constraints' rows read one by one, with three feet stuck and three free."""
    body = mujoco_mapping(mapping).build_body()
    w = body.world
    for f in w.foot_names[:3]:
        w.stick(f)
    V = np.full(len(mapping.muscles), mapping.motor_rest)
    for _ in range(100):
        body.step(V)
    m, d = w.mj_model, w.mj_data
    expect = np.zeros(len(w.foot_names))
    f6 = np.zeros(6)
    for k in range(d.ncon):
        g = set(d.contact.geom[k].tolist()) - {w._floor}
        feet = [i for i, fg in enumerate(w._foot_geom) if fg in g]
        if feet and d.contact.efc_address[k] >= 0:
            mujoco.mj_contactForce(m, d, k, f6)
            expect[feet[0]] += f6[0]
    got = w.contact_forces()
    assert (expect[3:] > 0).all()  # the free feet stand on the floor
    np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-12)
    stick = np.zeros((len(w.foot_names), 3))
    for r in range(0, d.ne, 3):
        stick[w._eq_foot[d.efc_id[r]]] = d.efc_force[r : r + 3]
    got_s = w.constraint_forces()
    assert np.abs(got_s[:3, 2]).min() > 0 and not got_s[3:].any()
    np.testing.assert_array_equal(got_s, stick)
    w.release(w.foot_names[0])  # released since the step: reads 0
    assert not w.constraint_forces()[0].any()
    w.close()
