"""PyBullet world for an insect-scale body: units, ground, solver, torque control, sticky feet.

Settings (docs/closed-loop.md explains each choice):

* CGS units (cm, g, s; gravity -981 cm/s²; :mod:`sns_compiler.body.units`).
* A flat ground plane built with ``GEOM_PLANE`` (no data files needed), friction 1.
* ``fixedTimeStep`` = dt (0.5 ms by default) with one substep (substeps divide reported contact
  forces), 30 solver iterations by default (the mapping's ``time`` section sets both), default
  ERP/CFM (large global CFM lets the body sink).
* Inertias from the URDF (``URDF_USE_INERTIA_FROM_FILE``); link and joint damping forced to 0.
* The default velocity motors are disabled (VELOCITY_CONTROL with force 0), then every step
  applies torques with TORQUE_CONTROL; commanded torques are logged by the caller (PyBullet
  reports 0 for them).
* Sticky feet: a ``JOINT_POINT2POINT`` constraint from the tarsus centre to the world, capped at
  ``foot_max_force`` per axis (2000 dyn ≈ 0.8 body weight; larger caps launch the body). A point
  to point constraint is a ball joint to the ground: it is SimRoach2's passive ball-and-socket
  tarsus in stance (paper §2.3, Fig. 2c). The tarsus sphere's centre is its COM, so the
  constraint's parent frame position is 0. While a foot is stuck its collision with the ground
  is off: the constraint alone carries it (its load is the constraint force); contact returns
  at release.

:class:`MusculoskeletalBody` adds the muscles and passive elements and the implicit
(backward-Euler) passive damper τ = -C·(M + dt·C)⁻¹·M·q̇, with M the joint block of
``calculateMassMatrix`` refreshed every ``damper_refresh`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..kernel import call_kernel
from .engine import pb
from .muscles import JointTorques, MuscleSet, PassiveSet, body_torques, implicit_damper_matrix, passive_step
from .units import GRAVITY
from .urdf_model import URDFModel, load_urdf


@dataclass
class WorldSettings:
    """Settings of a ``BodyWorld``, in CGS units (cm, g, s, dyn).

    Attributes:
        dt: physics step [s].
        solver_iterations: PyBullet solver iterations per step.
        engine_substeps: PyBullet substeps per physics step (torques held over the step);
            PyBullet divides reported contact forces by their number, so they are multiplied
            back here; constraint forces are reported as they are.
        friction: lateral friction coefficient of the ground and of every link.
        gravity: magnitude of gravity [cm/s²], pointing down -z.
        foot_max_force: cap of a sticky-foot constraint [dyn] per axis.
        fixed_base: hold the base link fixed in the air.
        base_height: height [cm] of the base link frame above the ground; None puts the feet
            on the ground.
        damper_refresh: physics steps between refreshes of the implicit damper's mass matrix.
        stuck_contact: keep a stuck foot's ground contact on (the behaviour before 0.5 ms
            steps, 2.4x slower in stance); for comparisons only.
    """

    dt: float = 5e-4  # s (physics step)
    solver_iterations: int = 30
    # PyBullet substeps per physics step (torques held over the step); PyBullet reports contact
    # forces divided by their number (multiplied back here), constraint forces as they are
    engine_substeps: int = 1
    friction: float = 1.0
    gravity: float = GRAVITY  # cm/s²
    foot_max_force: float = 2000.0  # dyn per axis
    fixed_base: bool = False
    base_height: float | None = None  # cm above the ground of the base link frame; None: feet
    damper_refresh: int = 20  # physics steps between mass-matrix refreshes
    # keep a stuck foot's ground contact on (the behaviour before 0.5 ms steps; costs 2.4x in
    # stepSimulation for the same stance): for comparisons only
    stuck_contact: bool = False


class BodyWorld:
    """A PyBullet DIRECT client with a ground plane and one body loaded from a URDF.

    Every quantity is in CGS units (cm, g, s, dyn, rad). The body is placed with its lowest foot
    on the ground unless ``settings.base_height`` says otherwise.

    Args:
        urdf: the URDF file or an already parsed model.
        settings: the world's settings (default ``WorldSettings()``).
        feet: foot name → link (default: every link named ``<leg>_tarsus``, as ``<leg>``).

    Attributes:
        settings: the settings it was built with.
        model: the parsed URDF.
        client: the PyBullet client id (None once closed).
        body: the PyBullet body id.
        joints: the actuated (revolute) joints, in URDF order: the order of every joint vector.
        n: the number of actuated joints.
        foot_names: the feet, in the order of every per-foot array.
        stuck_mask: bool per foot, True while it is stuck.
        spawn_height: height [cm] the base link frame was placed at.
        total_mass: the body's mass [g] as PyBullet holds it.
        t: simulated time [s].
        steps: physics steps taken.
    """

    def __init__(
        self,
        urdf: str | Path | URDFModel,
        settings: WorldSettings | None = None,
        feet: dict[str, str] | None = None,
    ):
        self.settings = s = settings or WorldSettings()
        self.model = urdf if isinstance(urdf, URDFModel) else load_urdf(urdf)
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=s.dt,
            numSubSteps=s.engine_substeps if s.engine_substeps > 1 else 0,
            numSolverIterations=s.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )

        pb.setGravity(0, 0, -s.gravity, physicsClientId=c)
        plane_shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.plane = pb.createMultiBody(0, plane_shape, physicsClientId=c)
        pb.changeDynamics(self.plane, -1, lateralFriction=s.friction, physicsClientId=c)

        m = self.model
        feet = feet if feet is not None else _default_feet(m)
        self.foot_names = list(feet)
        z0, radius = spawn_height(m, feet, s.base_height)
        self.spawn_height = z0
        self.body = pb.loadURDF(
            str(m.file),
            basePosition=[0, 0, z0],
            useFixedBase=s.fixed_base,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        nj = pb.getNumJoints(self.body, physicsClientId=c)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(nj):
            info = pb.getJointInfo(self.body, j, physicsClientId=c)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.link_index[m.root] = -1
        self.joints = [n for n in m.movable_joints if m.joints[n].type == "revolute"]
        self.jidx = [self.joint_index[n] for n in self.joints]
        self.n = len(self.joints)
        for j in range(-1, nj):
            pb.changeDynamics(
                self.body,
                j,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                lateralFriction=s.friction,
                physicsClientId=c,
            )
        pb.setJointMotorControlArray(
            self.body, self.jidx, pb.VELOCITY_CONTROL, forces=[0.0] * self.n, physicsClientId=c
        )
        self.foot_link = {f: self.link_index[link] for f, link in feet.items()}
        self._link_to_foot = {self.foot_link[f]: i for i, f in enumerate(self.foot_names)}
        self.foot_radius = radius
        # a tarsus fixed to its parent link is constrained through that parent (see stick)
        self._carrier: dict[str, int] = {}
        for f, link in feet.items():
            pj = m.parent_joint(link)
            if pj is not None and pj.type == "fixed":
                self._carrier[f] = self.link_index[pj.parent]
        self.constraints: dict[str, int | None] = {f: None for f in self.foot_names}
        self._stuck_count = 0
        self.stuck_mask = np.zeros(len(self.foot_names), dtype=bool)  # per foot, in foot order
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self._fresh = False
        self.t = 0.0
        self.steps = 0
        # mass-matrix ordering: PyBullet orders DOFs by joint index
        self._mm_order = np.argsort(np.argsort(self.jidx))
        self._all_movable = sorted(self.jidx)
        self._masses = np.array(
            [pb.getDynamicsInfo(self.body, j, physicsClientId=c)[0] for j in range(-1, nj)]
        )
        self._inertia = np.array(
            [pb.getDynamicsInfo(self.body, j, physicsClientId=c)[2] for j in range(-1, nj)]
        )
        self.total_mass = float(self._masses.sum())

    # ---- state -----------------------------------------------------------------------------------
    def read_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles and speeds (actuated-joint order); cached until the next step."""
        if self._fresh:
            return self.q, self.qd
        states = pb.getJointStates(self.body, self.jidx, physicsClientId=self.client)
        self.q[:] = [st[0] for st in states]
        self.qd[:] = [st[1] for st in states]
        self._fresh = True
        return self.q, self.qd

    def set_joint_positions(self, q) -> None:
        """Place every actuated joint at angle ``q[i]`` [rad] with zero speed (a reset, not
        a simulated motion)."""
        for i, j in enumerate(self.jidx):
            pb.resetJointState(self.body, j, float(q[i]), 0.0, physicsClientId=self.client)
        self._fresh = False
        self.read_joints()

    def apply_torques(self, tau) -> None:
        """Command joint torques ``tau`` [dyn·cm], one per actuated joint, for the next step."""
        pb.setJointMotorControlArray(
            self.body, self.jidx, pb.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=self.client
        )

    def step(self) -> None:
        """Advance the physics by one step of ``settings.dt`` [s] with the torques applied."""
        self._fresh = False
        pb.stepSimulation(physicsClientId=self.client)
        self.t += self.settings.dt
        self.steps += 1

    def tilt(self) -> tuple[float, float, float]:
        """(roll, pitch, thorax COM height): rad, rad, cm."""
        p, o = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        roll, pitch, _ = pb.getEulerFromQuaternion(o)
        return roll, pitch, p[2]

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position of the base COM (cm), quaternion xyzw)."""
        p, o = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return np.array(p), np.array(o)

    def base_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """(linear velocity of the base COM [cm/s], angular velocity [rad/s]), world frame."""
        v, w = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        return np.array(v), np.array(w)

    def mass_matrix(self) -> np.ndarray:
        """Joint-space block (n x n, actuated-joint order) of the mass matrix at the current q."""
        qs = [0.0] * len(self._all_movable)
        order = {j: k for k, j in enumerate(self._all_movable)}
        for i, j in enumerate(self.jidx):
            qs[order[j]] = float(self.q[i])
        M = np.asarray(pb.calculateMassMatrix(self.body, qs, physicsClientId=self.client))
        k = M.shape[0] - len(self._all_movable)
        M = M[k:, k:]
        idx = [order[j] for j in self.jidx]
        return M[np.ix_(idx, idx)]

    # ---- feet -----------------------------------------------------------------------------------
    def foot_position(self, foot: str) -> np.ndarray:
        """World position [cm] of a foot's link (the tarsus centre, its centre of mass)."""
        st = pb.getLinkState(
            self.body, self.foot_link[foot], computeForwardKinematics=1, physicsClientId=self.client
        )
        return np.array(st[0])

    def foot_positions(self) -> np.ndarray:
        """World positions [cm] of every foot, shape (n_feet, 3), in ``foot_names`` order."""
        links = [self.foot_link[f] for f in self.foot_names]
        sts = pb.getLinkStates(self.body, links, computeForwardKinematics=1, physicsClientId=self.client)
        return np.array([st[0] for st in sts])

    def stick(self, foot: str) -> None:
        """Glue a tarsus to the ground where it is (a ball joint to the world)."""
        if self.constraints[foot] is not None:
            return
        c = self.client
        pos = self.foot_position(foot)
        link, local = self.foot_link[foot], [0.0, 0.0, 0.0]
        carrier = self._carrier.get(foot)
        if carrier is not None:
            # constrain the rigid carrier (tibia) at the tarsus centre: far cheaper for the
            # solver than constraining the 1 mg tarsus link, and the same point
            st = pb.getLinkState(self.body, carrier, computeForwardKinematics=1, physicsClientId=c)
            inv = pb.invertTransform(st[0], st[1])
            local = list(pb.multiplyTransforms(inv[0], inv[1], pos.tolist(), [0, 0, 0, 1])[0])
            link = carrier
        cid = pb.createConstraint(
            self.body, link, -1, -1, pb.JOINT_POINT2POINT, [0, 0, 0], local, pos.tolist(), physicsClientId=c
        )
        pb.changeConstraint(cid, maxForce=self.settings.foot_max_force, physicsClientId=self.client)
        self.constraints[foot] = cid
        self.stuck_mask[self.foot_names.index(foot)] = True
        # the constraint carries the stuck tarsus: its ground contact is switched off (the
        # solver then has one point-to-point row instead of a contact and a constraint
        # fighting over the same point; stepSimulation costs 0.41x). Touching and load of a
        # stuck foot come from the stick state and the constraint force.
        if not self.settings.stuck_contact:
            pb.setCollisionFilterPair(self.body, self.plane, self.foot_link[foot], -1, 0, physicsClientId=c)
            self._stuck_count += 1

    def release(self, foot: str) -> None:
        """Unglue a stuck foot (its ground contact returns at once); a free foot is left as is."""
        cid = self.constraints[foot]
        if cid is not None:
            pb.removeConstraint(cid, physicsClientId=self.client)
            self.constraints[foot] = None
            self.stuck_mask[self.foot_names.index(foot)] = False
            # contact returns the moment the foot is released
            if not self.settings.stuck_contact:
                pb.setCollisionFilterPair(
                    self.body, self.plane, self.foot_link[foot], -1, 1, physicsClientId=self.client
                )
                self._stuck_count -= 1

    def hold_link(self, link: str) -> int:
        """Fix a link to the world where it is (a rig: e.g. hold a joint's child link while
        the base is fixed, for isometric tests). Returns the constraint id."""
        c = self.client
        li = self.link_index[link]
        if li == -1:
            p, o = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        else:
            st = pb.getLinkState(self.body, li, computeForwardKinematics=1, physicsClientId=c)
            p, o = st[0], st[1]
        return pb.createConstraint(
            self.body, li, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], p, [0, 0, 0, 1], o, physicsClientId=c
        )

    def is_stuck(self, foot: str) -> bool:
        """Whether ``foot`` is glued to the ground now."""
        return self.constraints[foot] is not None

    def constraint_forces(self, out: np.ndarray | None = None) -> np.ndarray:
        """Per foot, the 3 constraint force components (0 for free feet), dyn."""
        if out is None:
            out = np.zeros((len(self.foot_names), 3))
        else:
            out[:] = 0.0
        for i, f in enumerate(self.foot_names):
            cid = self.constraints[f]
            if cid is not None:
                out[i] = pb.getConstraintState(cid, physicsClientId=self.client)[:3]
        return out

    def contact_forces(self, out: np.ndarray | None = None) -> np.ndarray:
        """Per foot, the ground's normal force on the tarsus (dyn); 0 for stuck feet, whose
        ground contact is off. Queries PyBullet only while some foot is free."""
        if out is None:
            out = np.zeros(len(self.foot_names))
        else:
            out[:] = 0.0
        if self._stuck_count == len(self.foot_names):
            return out
        link_to_foot = self._link_to_foot
        for cp in pb.getContactPoints(self.body, self.plane, physicsClientId=self.client):
            i = link_to_foot.get(cp[3])
            if i is not None and cp[8] <= 0.0:
                out[i] += cp[9]
        if self.settings.engine_substeps > 1:
            out *= self.settings.engine_substeps
        return out

    @property
    def n_stuck(self) -> int:
        """Number of feet whose ground contact is off because they are stuck (0 with
        ``stuck_contact``)."""
        return self._stuck_count

    def ground_force_total(self) -> float:
        """Sum of all ground normal forces on the body (feet and anything else), dyn."""
        total = sum(cp[9] for cp in pb.getContactPoints(self.body, self.plane, physicsClientId=self.client))
        return float(total) * max(1, self.settings.engine_substeps)

    def foot_loads(self) -> np.ndarray:
        """Vertical load carried by each foot: ground normal force plus the constraint's vertical
        support (dyn)."""
        return self.contact_forces() + np.abs(self.constraint_forces()[:, 2])

    # ---- energy ---------------------------------------------------------------------------------
    def mechanical_energy(self) -> tuple[float, float]:
        """(kinetic, gravitational potential) energy of the body, erg (g·cm²/s²)."""
        c = self.client
        g = self.settings.gravity
        p, o = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        v, w = pb.getBaseVelocity(self.body, physicsClientId=c)
        ke = 0.5 * self._masses[0] * float(np.dot(v, v))
        ke += _rot_ke(o, w, self._inertia[0])
        pe = self._masses[0] * g * p[2]
        n = len(self._masses) - 1
        sts = pb.getLinkStates(
            self.body, list(range(n)), computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=c
        )
        for k, st in enumerate(sts):
            m = self._masses[k + 1]
            ke += 0.5 * m * float(np.dot(st[6], st[6])) + _rot_ke(st[1], st[7], self._inertia[k + 1])
            pe += m * g * st[0][2]
        return float(ke), float(pe)

    def close(self) -> None:
        """Disconnect the PyBullet client; calling it again does nothing."""
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


def _rot_ke(orn, w, inertia_diag) -> float:
    R = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
    wl = R.T @ np.asarray(w)
    return 0.5 * float(np.sum(np.asarray(inertia_diag) * wl * wl))


def _default_feet(model: URDFModel) -> dict[str, str]:
    """Links named '<leg>_tarsus' -> {leg: link}."""
    return {name[: -len("_tarsus")]: name for name in model.links if name.endswith("_tarsus")}


def spawn_height(model: URDFModel, feet: dict[str, str], base_height: float | None) -> tuple[float, float]:
    """(height [cm] to place the base link frame at, the feet's sphere radius [cm]).

    ``base_height`` None: the lowest foot's sphere rests on the ground (the radius is looked up
    only then, 0 otherwise); else ``base_height`` itself."""
    if base_height is not None:
        return base_height, 0.0
    zs = [model.point(link)[2] for link in feet.values()]
    radius = _sphere_radius(model.file, list(feet.values()))
    return (-min(zs) + radius if zs else 1.0), radius


def _sphere_radius(file: str, links: list[str]) -> float:
    """Radius of the first collision sphere of the given links (0 if none)."""
    import xml.etree.ElementTree as ET

    root = ET.parse(file).getroot()
    for link in root.findall("link"):
        if link.get("name") in links:
            sph = link.find("collision/geometry/sphere")
            if sph is not None:
                return float(sph.get("radius"))
    return 0.0


def _plain_vector(a) -> bool:
    """A writeable 1-D C-contiguous float64 array (the voltage type of the compiled entry point)."""
    return (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1 and a.flags.c_contiguous
            and a.flags.writeable and a.flags.aligned)


class MusculoskeletalBody:
    """A :class:`BodyWorld` with muscles, passive elements and the implicit damper.

    ``step(V)`` does one physics step with motor-neuron voltages ``V`` (mV, one per muscle):
    read joints, update muscles (eqs. 1-3) and passive springs (eq. 4), apply the implicit
    damper, send the torques, step PyBullet.
    """

    def __init__(self, world: BodyWorld, muscles: MuscleSet, passive: PassiveSet):
        self.world = world
        self.muscles = muscles
        self.passive = passive
        n = world.n
        # the fused step's per-joint arrays, one bundle; the attributes are the same arrays
        self.torques = JointTorques(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                                    np.zeros((n, n)))
        jt = self.torques
        self.tau, self.tau_muscle, self.tau_passive, self.tau_damp = jt.total, jt.muscle, jt.passive, jt.damp
        self.c_joint, self.D = jt.c_joint, jt.D
        self._since_refresh = 10**9
        self.dissipated = 0.0  # energy removed by the passive damper (erg), if tracked
        self.track_dissipation = False  # set True to account ``dissipated`` (costs ~2 µs/step)
        self._tau_damp_prev = np.zeros(n)
        self._entries: dict = {}  # body_torques' compiled entry point (kernel.call_kernel)
        self._V_checked = None  # the last voltage array found plain (checked once, not per step)
        self._qd_prev = np.zeros(n)
        world.read_joints()

    def refresh_damper(self) -> None:
        """Recompute the implicit damper's matrix from the mass matrix at the current joint
        angles and the current joint damping coefficients (done every ``damper_refresh`` steps)."""
        w = self.world
        M = w.mass_matrix()
        self.D[:] = implicit_damper_matrix(M, self.c_joint, w.settings.dt)  # in place: the bundle's
        self._since_refresh = 0

    def compute_torques(self, V) -> np.ndarray:
        """Torques of one physics step (dyn·cm) for motor-neuron voltages ``V`` (mV, per
        muscle): one fused compiled call (:func:`sns_compiler.body.muscles.body_torques`);
        the damper's mass matrix is refreshed first when due."""
        w = self.world
        q, qd = w.read_joints()
        m, p = self.muscles, self.passive
        if self._since_refresh >= w.settings.damper_refresh:
            # the damping coefficients at this q, then M: as the unfused order computed them
            passive_step(q, qd, p.params, self.tau_passive, self.c_joint, p.tension)
            self.refresh_damper()
        self._since_refresh += 1
        if self.track_dissipation:
            # the damper torque of the previous step against that step's mean speed
            # (trapezoid): the speed changes within a step, most with engine substeps
            self.dissipated -= float(np.dot(self._tau_damp_prev, 0.5 * (self._qd_prev + qd))) * w.settings.dt
        if V is not self._V_checked:  # one compiled version: float64, C-contiguous, writeable
            if _plain_vector(V):
                self._V_checked = V  # the closed loop passes the same array every step
            else:
                V = np.array(V, dtype=np.float64)
        args = (q, qd, V, w.settings.dt, m.params, m.state, p.params, p.tension, self.torques)
        # through its compiled entry point, shared by every body of the process: numba's
        # dispatcher would type the bundles (namedtuples) in Python on every call (≈5 µs a step)
        call_kernel(body_torques, args, self._entries, ())
        if self.track_dissipation:
            self._tau_damp_prev[:] = self.tau_damp
            self._qd_prev[:] = qd
        return self.tau

    def step(self, V) -> None:
        """One physics step driven by motor-neuron voltages ``V`` [mV], one per muscle: compute
        the torques, apply them and step PyBullet."""
        self.compute_torques(V)
        self.world.apply_torques(self.tau)
        self.world.step()
