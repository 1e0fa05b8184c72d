"""MuJoCo world for an insect-scale body: the same interface as the PyBullet ``BodyWorld``.

A mapping selects it with ``time.engine: mujoco`` (SimRoach2's mapping does; ``mujoco`` is a
core dependency). :class:`MujocoWorld` offers every method and attribute
that :class:`sns_compiler.body.world.MusculoskeletalBody`, the closed loop and its recorder use,
in the same units (cm, g, s, dyn, rad), the same joint order (the URDF's actuated revolute
joints) and the same foot order, so the muscles, passive elements and the implicit damper
(computed by the project's kernel, :func:`sns_compiler.body.muscles.body_torques`) drive it
unchanged: the torques go in as ``qfrc_applied``.

How the body is built (docs/closed-loop.md, "The MuJoCo engine"):

* MuJoCo compiles the URDF itself, with a ``<mujoco><compiler/></mujoco>`` extension added to
  the text in memory: visuals discarded, inertias kept as written (``balanceinertia`` off),
  ``fusestatic`` off so that every link (the tarsi too) stays a body of its own name.
* The floor is a plane added to the world body; the base gets a free joint (none with
  ``fixed_base``) and is placed with its lowest foot on the ground, as in ``BodyWorld``.
* Gravity -``settings.gravity`` cm/s² along z, step ``dt / engine_substeps`` s, integrator
  ``implicitfast``, Newton solver, at most ``solver_iterations`` iterations (it stops at its
  tolerance, usually after 1-3), friction ``settings.friction`` (condim 3: sliding only).
* Only the floor and the body collide (no self-collision, as in PyBullet's default).
* Contacts, joint limits and the foot constraints are soft in MuJoCo: each takes ``solref =
  (settings.timeconst, 1)``, a time constant in s that does not depend on the step, and the
  feet and contacts an impedance near 1 (``eq_solimp``, ``contact_solimp``), an elliptic cone,
  ``impratio`` 10 and a no-slip pass, so that stuck and free feet hold as in PyBullet.
* Rigs: one inactive ``weld`` equality per link to the world (after the feet's, so the feet
  keep equality ids 0..5), anchored and activated by :meth:`MujocoWorld.hold_link`.
* Sticky feet: six ``connect`` equality constraints (ball joints from the tarsus centre to the
  world), inactive until :meth:`MujocoWorld.stick` moves the world anchor to the foot and
  activates one. While a foot is stuck its sphere's contact with the floor is off (as in
  ``BodyWorld``); its load is the constraint's vertical force.

Differences from PyBullet (measured in tests/body/test_mujoco_world.py and docs/closed-loop.md):
PyBullet's stick constraint is capped at ``foot_max_force`` per axis; a MuJoCo equality
constraint has no force limit, so by default nothing is capped (the closed loop's saturation
counter still counts the foot-steps at which a constraint force reaches the cap).
``foot_cap=True`` caps it through sliding anchors, but their slips are permanent where
PyBullet's foot returns to its pivot. Contacts and constraints are soft (time constant
``timeconst``) instead of PyBullet's ERP-corrected rows. The kinematic arrays MuJoCo computes
in a step are those of the state before the step; the pose queries here compute the current
one (as PyBullet reports). ``hold_link`` is a ``weld`` equality of the link to the world (one
per link, built inactive; the feet's time constant, impedance ``hold_solimp``), so a held link gives a little
under load where PyBullet's fixed constraint is rigid (tests/body/test_mujoco_world.py measures
it). Video frames are drawn by PyBullet's TinyRenderer from a kinematic PyBullet copy of the
body (:mod:`sns_compiler.body.render`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from ..errors import Loc, SNSError
from .urdf_model import URDFModel, load_urdf
from .world import MusculoskeletalBody, WorldSettings, _default_feet, spawn_height

_COMPILER = ('<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false" '
             'strippath="false" angle="radian" autolimits="true"/></mujoco>')


def import_mujoco():
    """The ``mujoco`` module, or one clear SNSError when it is not installed. MuJoCo's warnings
    (e.g. "Nan, Inf or huge value in QACC", as a run diverges) go to standard error, prefixed
    ``mujoco:``, instead of into a MUJOCO_LOG.TXT file in the working directory."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SNSError.at(
            Loc("time.engine"), f"the MuJoCo engine needs the 'mujoco' package ({exc})",
            "pip install 'mujoco>=4.2' (a dependency of sns-compiler), or time.engine: pybullet",
        ) from None
    if mujoco.get_mju_user_warning() is not _warn_to_stderr:
        mujoco.set_mju_user_warning(_warn_to_stderr)
    return mujoco


def _warn_to_stderr(text: str) -> None:
    """MuJoCo's warning handler: one line on standard error."""
    import sys

    print(f"mujoco: {text.strip()}", file=sys.stderr, flush=True)


@dataclass
class MujocoSettings(WorldSettings):
    """Settings of a :class:`MujocoWorld`: those of ``WorldSettings`` (``solver_iterations`` is
    MuJoCo's iteration cap, ``engine_substeps`` the MuJoCo steps per physics step with the
    torques held, ``foot_max_force`` is enforced only with ``foot_cap``) and:

    Attributes:
        timeconst: time constant [s] of the soft contacts, joint limits and foot constraints
            (``solref[0]``, damping ratio 1); MuJoCo raises it to 2 steps when it is shorter.
        eq_solimp: impedance d of the foot constraints (``solimp[0:2]``; 1 is a hard
            constraint). MuJoCo's default 0.9-0.95 lets a stuck foot of these light legs
            creep 0.2 mm under its load and the thorax stand 3 % low; 0.9999 holds it to 0.5 µm.
        contact_solimp: impedance d of the floor contacts (``solimp[0:2]``).
        hold_solimp: impedance d of the rigs' welds (:meth:`MujocoWorld.hold_link`): a held
            link is a rig's fixture, kept hard whatever the feet's impedance.
        cone: ``"elliptic"`` (a Coulomb cone) or ``"pyramidal"`` (MuJoCo's default).
        impratio: ratio of the friction rows' impedance to the normal's (MuJoCo's default 1).
            Soft friction lets a loaded free foot creep: standing on free feet for 1 s at
            0.1 ms steps, MuJoCo's defaults (pyramidal, 1, contact d 0.9-0.95) leave the thorax at
            0.94 cm against PyBullet's 1.04; elliptic, 10 and d 0.9999 give 1.03 cm.
        integrator: MuJoCo's integrator (``"implicitfast"``, ``"implicit"``, ``"euler"``).
        joint_damping: ``"kernel"``: the passive damper is the project's implicit damper torque
            (computed with the joint block of the mass matrix, as with PyBullet); ``"mujoco"``:
            its coefficients go to MuJoCo's ``dof_damping`` (refreshed every
            ``damper_refresh`` steps), which ``implicitfast`` integrates implicitly with the
            whole body and its constraints; the recorded torque then lacks the damper's part.
        foot_cap: False (default): a stuck foot is tied to the world, its force uncapped.
            True: the foot is tied to an anchor, a small body on three slide joints along the
            world axes whose dry friction (``frictionloss``) is ``foot_max_force``: the force
            is capped per axis as in PyBullet, but a slip is permanent (the anchor stays where
            it slid), whereas PyBullet's capped constraint pulls the foot back to its pivot once
            the force falls below the cap. Measured on the scripted tripod (10 Hz, 0.1 ms): the
            uncapped tie walks 94 % of PyBullet's reference distance, the anchors 57 %.
        anchor_mass: mass [g] of each anchor (it moves only while its foot slips).
        noslip_iterations: iterations of MuJoCo's no-slip pass, which solves the dry friction
            (the anchors' and the floor's) again without the soft solver's regularisation.
            Without it an anchor of mass m creeps under a force f at about 1e-4·f·dt/m (measured
            0.6 mm in 1 s of standing for 1 mg anchors); with it the anchors hold (1e-14 cm/s).
    """

    timeconst: float = 0.002  # s
    eq_solimp: float = 0.9999  # impedance of the foot constraints (1: hard)
    hold_solimp: float = 0.9999  # impedance of the hold_link welds
    contact_solimp: float = 0.9999  # impedance of the floor contacts (1: hard)
    cone: str = "elliptic"
    impratio: float = 10.0
    integrator: str = "implicitfast"
    joint_damping: str = "kernel"
    foot_cap: bool = False
    anchor_mass: float = 1e-3  # g
    noslip_iterations: int = 3


def _quat_xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    return np.array([q_wxyz[1], q_wxyz[2], q_wxyz[3], q_wxyz[0]])


def principal_frame(inertia: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of the principal axes of a symmetric 3x3 inertia [g·cm²] in
    the frame it is written in, the axes ordered and signed closest to that frame (the
    rotation nearest the identity). PyBullet reports a base's orientation in this frame."""
    _, V = np.linalg.eigh(inertia)
    order = [int(np.argmax(np.abs(V[i]))) for i in range(3)]
    if len(set(order)) < 3:  # no axis-by-axis match (repeated moments): the identity is kept
        return np.array([1.0, 0.0, 0.0, 0.0])
    R = V[:, order]
    R = R * np.sign(np.diag(R))
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
    w = np.sqrt(max(0.0, 1.0 + np.trace(R))) / 2.0
    if w < 1e-6:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                     (R[1, 0] - R[0, 1]) / (4 * w)])


def _run(idx: np.ndarray) -> slice | None:
    """The slice equal to an index array of consecutive integers, else None."""
    if len(idx) and np.array_equal(idx, idx[0] + np.arange(len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return None


def euler_from_quaternion(q_xyzw) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad] of a quaternion (x, y, z, w): R = Rz(yaw)·Ry(pitch)·Rx(roll),
    the convention of PyBullet's ``getEulerFromQuaternion``. (``math`` on floats: the same
    libm values as numpy's, without numpy's per-call cost; the closed loop checks the tilt
    every millisecond.)"""
    x, y, z, w = q_xyzw
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(min(1.0, max(-1.0, s)))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


class MujocoWorld:
    """A MuJoCo model and data with a floor and one body compiled from a URDF.

    The interface of :class:`sns_compiler.body.world.BodyWorld` (CGS units: cm, g, s, dyn,
    rad); the body is placed with its lowest foot on the ground unless ``settings.base_height``
    says otherwise.

    Args:
        urdf: the URDF file or an already parsed model.
        settings: the world's settings (default ``MujocoSettings()``); a plain
            ``WorldSettings`` takes the MuJoCo defaults for the rest.
        feet: foot name → link (default: every link named ``<leg>_tarsus``, as ``<leg>``).

    Attributes:
        settings, model, joints, jidx, n, foot_names, stuck_mask, spawn_height, total_mass,
        foot_radius, t, steps: as in ``BodyWorld`` (``jidx`` are MuJoCo joint ids).
        mj_model, mj_data: MuJoCo's model and data.
        client: None (no PyBullet client; a video draws a kinematic PyBullet copy of the body).
        held: the links held by :meth:`hold_link`, in the order they were first held.
    """

    client = None

    def __init__(
        self,
        urdf: str | Path | URDFModel,
        settings: WorldSettings | None = None,
        feet: dict[str, str] | None = None,
    ):
        mujoco = import_mujoco()
        self._mj = mujoco
        s = settings or MujocoSettings()
        if not isinstance(s, MujocoSettings):
            s = MujocoSettings(**{k: getattr(s, k) for k in WorldSettings.__dataclass_fields__})
        self.settings = s
        self.model = m = urdf if isinstance(urdf, URDFModel) else load_urdf(urdf)
        feet = feet if feet is not None else _default_feet(m)
        self.foot_names = list(feet)
        z0, radius = spawn_height(m, feet, s.base_height)  # as BodyWorld places it
        self.spawn_height = z0
        self.foot_radius = radius

        text = Path(m.file).read_text()
        text, k = re.subn(r"(<robot\b[^>]*>)", lambda mt: mt.group(1) + _COMPILER, text, count=1)
        if k != 1:
            raise SNSError.at(Loc(str(m.file)), "no <robot> element", "a URDF file")
        spec = mujoco.MjSpec.from_string(text)
        spec.option.timestep = s.dt / max(1, s.engine_substeps)
        spec.option.gravity = [0.0, 0.0, -s.gravity]
        spec.option.integrator = {
            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
            "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
            "euler": mujoco.mjtIntegrator.mjINT_EULER,
        }[s.integrator]
        spec.option.cone = (mujoco.mjtCone.mjCONE_ELLIPTIC if s.cone == "elliptic"
                            else mujoco.mjtCone.mjCONE_PYRAMIDAL)
        spec.option.impratio = s.impratio
        spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
        spec.option.iterations = s.solver_iterations
        spec.option.noslip_iterations = s.noslip_iterations
        # a diverging state stays non-finite (the closed loop's check stops the run) instead of
        # MuJoCo's default of silently resetting it to the initial pose
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        root = spec.body(m.root)
        root.pos = [0.0, 0.0, z0]
        if not s.fixed_base:
            root.add_freejoint()
        floor = spec.worldbody.add_geom()
        floor.name = "floor"
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0.0, 0.0, 1.0]  # infinite plane
        floor.friction = [s.friction, 0.0, 0.0]
        floor.contype, floor.conaffinity = 0, 1
        for g in spec.geoms:
            if g.name != "floor":
                g.contype, g.conaffinity = 1, 0  # the body collides with the floor only
                g.friction = [s.friction, 0.0, 0.0]
        capped = s.foot_cap and np.isfinite(s.foot_max_force)
        for f, link in feet.items():
            other = "world"
            if capped:
                # the anchor: a point mass on x, y, z slides (dry friction = the cap while stuck),
                # gravity compensated so that it stays put while its foot is free
                other = f"anchor_{f}"
                a = spec.worldbody.add_body()
                a.name = other
                a.explicitinertial = True
                a.mass = s.anchor_mass
                a.inertia = [s.anchor_mass * 1e-4] * 3  # g·cm² (a 0.1 mm point; no rotation dof)
                a.gravcomp = 1.0
                for axis, ax in zip("xyz", np.eye(3)):
                    j = a.add_joint()
                    j.name = f"anchor_{f}_{axis}"
                    j.type = mujoco.mjtJoint.mjJNT_SLIDE
                    j.axis = ax
            eq = spec.add_equality()
            eq.name = f"stick_{f}"
            eq.type = mujoco.mjtEq.mjEQ_CONNECT
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1, eq.name2 = link, other
            eq.active = False
        # one weld per link to the world, inactive until hold_link anchors and activates it
        # (added after the feet: the stick constraints keep equality ids 0..n_feet-1, so their
        # rows come first in the constraint arrays)
        for link in m.links:
            eq = spec.add_equality()
            eq.name = f"hold_{link}"
            eq.type = mujoco.mjtEq.mjEQ_WELD
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1, eq.name2 = link, "world"
            eq.active = False
        self.mj_model = mm = spec.compile()
        mm.geom_solref[:] = (s.timeconst, 1.0)
        mm.geom_solimp[:, 0:2] = s.contact_solimp
        mm.eq_solref[:] = (s.timeconst, 1.0)
        mm.eq_solimp[:, 0:2] = s.eq_solimp
        mm.eq_solimp[mm.eq_type == mujoco.mjtEq.mjEQ_WELD, 0:2] = s.hold_solimp
        mm.jnt_solref[:] = (s.timeconst, 1.0)
        mm.dof_solref[:] = (s.timeconst, 1.0)  # the anchors' dry friction
        mm.dof_solimp[:, 0:2] = s.eq_solimp
        self.mj_data = d = mujoco.MjData(mm)

        name = mujoco.mj_id2name
        jnames = {name(mm, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(mm.njnt)}
        self.joints = [n for n in m.movable_joints if m.joints[n].type == "revolute"]
        missing = [j for j in self.joints if j not in jnames]
        if missing:
            raise SNSError.at(Loc(str(m.file)), f"MuJoCo did not compile joint '{missing[0]}'",
                              "every revolute joint of the URDF")
        self.jidx = [jnames[j] for j in self.joints]
        self.n = len(self.joints)
        self._qadr = np.array([mm.jnt_qposadr[j] for j in self.jidx], dtype=np.int64)
        self._dadr = np.array([mm.jnt_dofadr[j] for j in self.jidx], dtype=np.int64)
        # a contiguous run of dofs is written with one slice
        self._dslice = _run(self._dadr)
        bid = {name(mm, mujoco.mjtObj.mjOBJ_BODY, b): b for b in range(mm.nbody)}
        self.link_index = {ln: bid[ln] for ln in m.links if ln in bid}
        self._root = bid[m.root]
        # PyBullet's base orientation is that of the base's principal axes
        self._base_iquat = principal_frame(m.links[m.root].inertia)
        self._orn = np.zeros(4)
        self._foot_body = np.array([bid[feet[f]] for f in self.foot_names], dtype=np.int64)
        self._foot_geom = np.full(len(self.foot_names), -1, dtype=np.int64)
        for i, b in enumerate(self._foot_body):
            gs = [g for g in range(mm.ngeom) if mm.geom_bodyid[g] == b]
            if gs:
                self._foot_geom[i] = gs[0]
        self._geom_to_foot = {int(g): i for i, g in enumerate(self._foot_geom) if g >= 0}
        self._geom_foot = np.full(mm.ngeom, -1, dtype=np.int64)  # geom id -> foot index (-1: none)
        for g, i in self._geom_to_foot.items():
            self._geom_foot[g] = i
        self._floor = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._eq = np.array([mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_EQUALITY, f"stick_{f}")
                             for f in self.foot_names], dtype=np.int64)
        self._capped = capped
        if capped:  # per foot: the anchor's 3 qpos and dof addresses
            aj = [[jnames[f"anchor_{f}_{a}"] for a in "xyz"] for f in self.foot_names]
            self._anchor_q = np.array([[mm.jnt_qposadr[j] for j in js] for js in aj], dtype=np.int64)
            self._anchor_d = np.array([[mm.jnt_dofadr[j] for j in js] for js in aj], dtype=np.int64)
        self._hold_eq = {ln: mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_EQUALITY, f"hold_{ln}")
                         for ln in m.links}
        self.held: list[str] = []  # the links held (hold_link), in the order they were held
        self._eq_foot = np.zeros(mm.neq, dtype=np.int64)  # equality id -> foot index
        self._eq_foot[self._eq] = np.arange(len(self._eq))
        self.constraints: dict[str, int | None] = {f: None for f in self.foot_names}
        self._stuck_count = 0
        self.stuck_mask = np.zeros(len(self.foot_names), dtype=bool)
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self._fresh = False
        self._kin_fresh = False
        self.t = 0.0
        self.steps = 0
        self._substeps = max(1, s.engine_substeps)
        self._M = np.zeros((mm.nv, mm.nv))
        self._body_ids = np.array(sorted(self.link_index.values()), dtype=np.int64)
        self._dofs = np.flatnonzero(np.isin(mm.dof_bodyid, self._body_ids))  # the body's dofs
        self.total_mass = float(mm.body_mass[self._body_ids].sum())
        mujoco.mj_forward(mm, d)
        self._kin_fresh = True
        self.read_joints()

    # ---- state -----------------------------------------------------------------------------------
    def _kinematics(self) -> None:
        """Body poses of the current state (MuJoCo's step leaves those of the state before)."""
        if not self._kin_fresh:
            self._mj.mj_kinematics(self.mj_model, self.mj_data)
            self._kin_fresh = True

    def read_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles and speeds (actuated-joint order); cached until the next step."""
        if self._fresh:
            return self.q, self.qd
        d = self.mj_data
        _gather_joints(d.qpos, self._qadr, self.q, d.qvel, self._dadr, self.qd)
        self._fresh = True
        return self.q, self.qd

    def set_joint_positions(self, q) -> None:
        """Place every actuated joint at angle ``q[i]`` [rad] with zero speed (a reset)."""
        d = self.mj_data
        d.qpos[self._qadr] = np.asarray(q, dtype=float)
        d.qvel[self._dadr] = 0.0
        self._fresh = False
        self._kin_fresh = False
        self._kinematics()
        self.read_joints()

    def apply_torques(self, tau) -> None:
        """Command joint torques ``tau`` [dyn·cm], one per actuated joint, for the next step."""
        if self._dslice is not None:
            self.mj_data.qfrc_applied[self._dslice] = tau
        else:
            self.mj_data.qfrc_applied[self._dadr] = tau

    def step(self) -> None:
        """Advance the physics by one step of ``settings.dt`` [s] with the torques applied."""
        self._fresh = False
        self._kin_fresh = False
        mj, m, d = self._mj, self.mj_model, self.mj_data
        for _ in range(self._substeps):
            mj.mj_step(m, d)
        self.t += self.settings.dt
        self.steps += 1

    def _base_orientation(self) -> np.ndarray:
        """The base's principal-axes orientation now, quaternion wxyz (into ``self._orn``)."""
        self._kinematics()
        self._mj.mju_mulQuat(self._orn, self.mj_data.xquat[self._root], self._base_iquat)
        return self._orn

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position of the base COM (cm), quaternion xyzw)."""
        orn = self._base_orientation()
        return self.mj_data.xipos[self._root].copy(), _quat_xyzw(orn)

    def tilt(self) -> tuple[float, float, float]:
        """(roll, pitch, thorax COM height): rad, rad, cm (the base pose's, as floats)."""
        w, x, y, z = self._base_orientation().tolist()
        roll, pitch, _ = euler_from_quaternion((x, y, z, w))
        return roll, pitch, float(self.mj_data.xipos[self._root, 2])

    def base_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """(linear velocity of the base COM [cm/s], angular velocity [rad/s]), world frame."""
        self._mj.mj_forward(self.mj_model, self.mj_data)  # cvel of the current state
        self._kin_fresh = True
        res = np.zeros(6)
        mj = self._mj
        mj.mj_objectVelocity(self.mj_model, self.mj_data, mj.mjtObj.mjOBJ_BODY, self._root, res, 0)
        return res[3:].copy(), res[:3].copy()

    def mass_matrix(self) -> np.ndarray:
        """Joint-space block (n x n, actuated-joint order) of the mass matrix at the current q."""
        mj, m, d = self._mj, self.mj_model, self.mj_data
        self._kinematics()
        mj.mj_comPos(m, d)
        mj.mj_makeM(m, d)
        mj.mj_fullM(m, d, self._M)
        return self._M[np.ix_(self._dadr, self._dadr)]

    # ---- feet -----------------------------------------------------------------------------------
    def foot_position(self, foot: str) -> np.ndarray:
        """World position [cm] of a foot's link (the tarsus centre, its centre of mass)."""
        self._kinematics()
        return self.mj_data.xipos[self._foot_body[self.foot_names.index(foot)]].copy()

    def foot_positions(self) -> np.ndarray:
        """World positions [cm] of every foot, shape (n_feet, 3), in ``foot_names`` order."""
        self._kinematics()
        return self.mj_data.xipos[self._foot_body]

    def stick(self, foot: str) -> None:
        """Glue a tarsus to the ground where it is: its ``connect`` constraint is anchored at the
        tarsus centre in the world and activated; the tarsus's floor contact is switched off."""
        if self.constraints[foot] is not None:
            return
        i = self.foot_names.index(foot)
        self._kinematics()
        m, d = self.mj_model, self.mj_data
        b, e = self._foot_body[i], int(self._eq[i])
        R = d.xmat[b].reshape(3, 3)
        m.eq_data[e, 0:3] = R.T @ (d.xipos[b] - d.xpos[b])  # the tarsus centre in its body frame
        if self._capped:  # the anchor is moved to the tarsus centre, at rest
            d.qpos[self._anchor_q[i]] = d.xipos[b]
            d.qvel[self._anchor_d[i]] = 0.0
            m.dof_frictionloss[self._anchor_d[i]] = self.settings.foot_max_force
            m.eq_data[e, 3:6] = 0.0
        else:
            m.eq_data[e, 3:6] = d.xipos[b]  # the tarsus centre in the world
        d.eq_active[e] = 1
        self.constraints[foot] = e
        self.stuck_mask[i] = True
        if not self.settings.stuck_contact and self._foot_geom[i] >= 0:
            m.geom_contype[self._foot_geom[i]] = 0
            self._stuck_count += 1

    def release(self, foot: str) -> None:
        """Unglue a stuck foot (its floor contact returns at once); a free foot is left as is."""
        e = self.constraints[foot]
        if e is None:
            return
        i = self.foot_names.index(foot)
        self.mj_data.eq_active[e] = 0
        if self._capped:
            self.mj_model.dof_frictionloss[self._anchor_d[i]] = 0.0
            self.mj_data.qvel[self._anchor_d[i]] = 0.0
        self.constraints[foot] = None
        self.stuck_mask[i] = False
        if not self.settings.stuck_contact and self._foot_geom[i] >= 0:
            self.mj_model.geom_contype[self._foot_geom[i]] = 1
            self._stuck_count -= 1

    def anchor_position(self, foot: str) -> np.ndarray | None:
        """Where [cm] a stuck foot is tied (its anchor, which slides beyond the force cap), or
        None for a free foot."""
        e = self.constraints[foot]
        if e is None:
            return None
        if self._capped:
            return self.mj_data.qpos[self._anchor_q[self.foot_names.index(foot)]].copy()
        return self.mj_model.eq_data[e, 3:6].copy()

    def is_stuck(self, foot: str) -> bool:
        """Whether ``foot`` is glued to the ground now."""
        return self.constraints[foot] is not None

    @property
    def n_stuck(self) -> int:
        """Number of feet whose floor contact is off because they are stuck."""
        return self._stuck_count

    def constraint_forces(self, out: np.ndarray | None = None) -> np.ndarray:
        """Per foot, the 3 world-frame components of its constraint's force on the tarsus in the
        last step (0 for free feet, and for a foot stuck since that step), dyn."""
        if out is None:
            out = np.zeros((len(self.foot_names), 3))
        d = self.mj_data
        # the equality rows come first, in equality-id order: 3 per active connect (the stick
        # constraints, ids 0..n_feet-1), then 6 per active weld (the held links)
        _stick_forces(d.ne - 6 * len(self.held), d.efc_id, d.efc_force, self._eq_foot, self.stuck_mask, out)
        return out

    def contact_forces(self, out: np.ndarray | None = None) -> np.ndarray:
        """Per foot, the floor's normal force on the tarsus in the last step (dyn); 0 for stuck
        feet, whose floor contact is off."""
        if out is None:
            out = np.zeros(len(self.foot_names))
        if self._stuck_count == len(self.foot_names) or self.mj_data.ncon == 0:
            out[:] = 0.0
            return out
        d = self.mj_data
        con = d.contact
        _floor_forces(d.ncon, con.geom, con.efc_address, con.dim, d.efc_force, self._floor,
                      self._geom_foot, self.settings.cone != "elliptic", out)
        return out

    def ground_force_total(self) -> float:
        """Sum of all floor normal forces on the body (feet and anything else), dyn."""
        d = self.mj_data
        total = 0.0
        f6 = np.zeros(6)
        for k in range(d.ncon):
            if d.contact.efc_address[k] >= 0:
                self._mj.mj_contactForce(self.mj_model, d, k, f6)
                total += f6[0]
        return float(total)

    def foot_loads(self) -> np.ndarray:
        """Vertical load carried by each foot: floor normal force plus the constraint's vertical
        support (dyn)."""
        return self.contact_forces() + np.abs(self.constraint_forces()[:, 2])

    def hold_link(self, link: str) -> int:
        """Fix a link to the world where it is (a rig: e.g. hold a joint's child link while
        the base is fixed, for isometric tests): the link's ``weld`` equality to the world is
        anchored at its centre of mass and orientation now and activated (hard, with the feet's
        ``eq_solimp`` and ``timeconst``). Returns the constraint id (MuJoCo's equality id).
        Holding a held link again re-anchors it where it is."""
        e = self._hold_eq[link]
        b = self.link_index[link]
        self._kinematics()
        m, d = self.mj_model, self.mj_data
        # the weld's error is (x_b + R_b·data[3:6]) - data[0:3] in position and
        # q_b ⊗ data[6:10] against the world's identity in orientation: zero now
        m.eq_data[e, 0:3] = d.xipos[b]  # the COM in the world
        m.eq_data[e, 3:6] = m.body_ipos[b]  # the COM in the link frame
        qinv = np.zeros(4)
        self._mj.mju_negQuat(qinv, d.xquat[b])
        m.eq_data[e, 6:10] = qinv
        m.eq_data[e, 10] = 1.0  # torquescale: the rotation rows as the translation ones
        d.eq_active[e] = 1
        if link not in self.held:
            self.held.append(link)
        return int(e)

    # ---- energy ---------------------------------------------------------------------------------
    def mechanical_energy(self) -> tuple[float, float]:
        """(kinetic, gravitational potential) energy of the body, erg (g·cm²/s²); the potential
        is m·g·z of every link's COM (z = 0 at the floor), as in ``BodyWorld``."""
        mj, m, d = self._mj, self.mj_model, self.mj_data
        mj.mj_forward(m, d)
        self._kin_fresh = True
        mj.mj_fullM(m, d, self._M)
        v = d.qvel[self._dofs]
        ke = 0.5 * float(v @ self._M[np.ix_(self._dofs, self._dofs)] @ v)
        bs = self._body_ids
        pe = float(np.sum(m.body_mass[bs] * d.xipos[bs, 2])) * self.settings.gravity
        return ke, pe

    def close(self) -> None:
        """Drop the MuJoCo model and data; calling it again does nothing."""
        self.mj_data = None  # type: ignore[assignment]
        self.mj_model = None  # type: ignore[assignment]


class MujocoBody(MusculoskeletalBody):
    """A :class:`MusculoskeletalBody` on a :class:`MujocoWorld`: the same muscles, passive
    elements and fused torques; with ``settings.joint_damping == "mujoco"`` the passive
    damper's coefficients are handed to MuJoCo (``dof_damping``) instead of becoming a torque."""

    def refresh_damper(self) -> None:
        """As ``MusculoskeletalBody.refresh_damper``, or with MuJoCo's damping: set
        ``dof_damping`` [dyn·cm·s/rad] to the joint damping coefficients and the kernel's damper
        matrix to 0."""
        w = self.world
        if getattr(w.settings, "joint_damping", "kernel") != "mujoco":
            super().refresh_damper()
            return
        w.mj_model.dof_damping[w._dadr] = self.c_joint
        self.D[:] = 0.0
        self._since_refresh = 0


@njit(cache=True, nogil=True)
def _gather_joints(qpos, qadr, q, qvel, dadr, qd):  # pragma: no cover - compiled
    """q = qpos[qadr], qd = qvel[dadr] (one compiled call: np.take with ``out`` costs ~1 µs)."""
    for i in range(qadr.shape[0]):
        q[i] = qpos[qadr[i]]
        qd[i] = qvel[dadr[i]]


@njit(cache=True, nogil=True)
def _stick_forces(ne, efc_id, efc_force, eq_foot, stuck, out):  # pragma: no cover - compiled
    """The stick constraints' forces into ``out`` (feet x 3, dyn): the first ``ne`` equality
    rows, 3 per active connect in equality-id order; 0 for free feet and for a foot released
    since the step."""
    out[:] = 0.0
    for r in range(0, max(ne, 0) - 2, 3):
        i = eq_foot[efc_id[r]]
        out[i, 0] = efc_force[r]
        out[i, 1] = efc_force[r + 1]
        out[i, 2] = efc_force[r + 2]
    for i in range(out.shape[0]):
        if not stuck[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 0.0


@njit(cache=True, nogil=True)
def _floor_forces(ncon, geom, efc_address, dim, efc_force, floor, geom_foot, pyramidal, out):
    """Each foot's floor normal force (dyn) summed over its contacts: the normal row of an
    elliptic contact, the 2(dim - 1) rows of a pyramidal one (their sum is the normal force)."""
    out[:] = 0.0
    for k in range(min(ncon, geom.shape[0])):
        a = geom[k, 0]
        other = geom[k, 1] if a == floor else a
        i = geom_foot[other] if 0 <= other < geom_foot.shape[0] else -1
        adr = efc_address[k]
        if i < 0 or adr < 0:
            continue
        if pyramidal:
            nrow = 2 * (dim[k] - 1) if dim[k] > 1 else 1
            acc = 0.0
            for r in range(adr, adr + nrow):
                acc += efc_force[r]
            out[i] += acc
        else:
            out[i] += efc_force[adr]
