"""Linear Hill muscles and passive joint elements (SimRoach2 paper eqs. 1-4), in numba.

Every kernel takes plain arrays, works for all muscles at once and allocates nothing.

Geometry
--------
Each muscle spans one hinge joint. It is attached at a point ``p`` fixed on the parent link and
a point ``c`` fixed on the child link. Both are stored relative to the joint origin ``o`` and
expressed in the parent link frame: ``pr = p - o`` and ``cr0 = c(q=0) - o``; ``axis`` is the
joint axis in the parent frame. At joint angle q the child point is ``o + R(axis, q)·cr0``, so

    L(q)    = |R(axis, q)·cr0 - pr|                       (muscle length)
    dL/dq   = (c - p)·(axis × (c - o)) / L                 (minus the moment arm)
    ẋ       = dL/dq · q̇                                   (lengthening speed)
    τ       = -T · dL/dq                                   (joint torque of a tension T > 0)

which is exact (virtual work) because the muscle's two attachment links are related only by this
joint's rotation. It needs joint angles and speeds only (no link-state queries).

Tension (eqs. 1-3)
------------------
    T_ce = T_max / (1 + exp(S_m·(x_off - V))) + y_off,   clipped at >= 0 (AnimatLab)
    A    = max(0, 1 - Δx²/l_width²) · T_ce,              Δx = L - L_rest
    dT/dt = (k_se/b)·(k_pe·Δx + b·ẋ - (1 + k_pe/k_se)·T + A)

Integration: eq. (1) is linear in T with time constant τ_T = b/(k_se + k_pe) (1.78 ms for the
paper's 45 N/m, 11.24 N/m, 0.1 N·s/m). With Δx, ẋ and A held over a step (zero-order hold, as
AnimatLab holds the motor-neuron voltage), its exact solution is

    T ← T_ss + (T - T_ss)·exp(-dt/τ_T),   T_ss = k_se/(k_se + k_pe)·(k_pe·Δx + b·ẋ + A)

which is unconditionally stable for any dt (explicit Euler would need dt < 2·τ_T and is
inaccurate near it) and exact for an isometric step. The output tension
is clip(T, 0, ∞): a muscle pulls and never pushes. The remaining stability bound is that of the
explicit coupling of tensions with the rigid-body step: a mode of frequency ω is stable while
ω·dt < 2, with the stiffness of a muscle at the time scale of one step that of its series
element (k_se·(dL/dq)²) plus the passive spring's; sns_compiler.body.modes computes the fastest
mode (1828 rad/s for SimRoach2: ω·dt = 0.91 at the default 0.5 ms; docs/closed-loop.md). The
passive damper would not be stable explicitly (an overdamped joint damper needs steps of about
25 µs here), hence its implicit treatment.

Passive element (eq. 4)
-----------------------
A spring and damper along the flexor's line (same attachment points):
pulling tension T_pass = k_pass·(L - x_rest) + c_pass·ẋ (the paper writes the spring term as
k_pass·(x_rest - x) with tension counted positive when it pushes the joint back; the joint torque
is the same). The spring torque is returned explicitly; the damper is returned as a joint-space
damping coefficient C_j = c_pass·(dL/dq)² for the implicit (backward-Euler) damper of
:mod:`sns_compiler.body.world`, because an explicit overdamped joint damper is unstable at any
practical dt once joints are coupled (its limit is about 25 µs here).

Units: whatever consistent set the caller uses; the body code uses CGS (cm, g, s, dyn) with V,
x_off in mV and S_m in 1/mV.

Array bundles
-------------
The kernels take their arrays in named bundles, :class:`MuscleParams`, :class:`MuscleState`,
:class:`PassiveParams` and :class:`JointTorques`: ``typing.NamedTuple`` classes of arrays, one
entry per muscle (or joint). A NamedTuple is chosen over a numba ``structref`` or ``jitclass``
because numba passes it as a plain (heterogeneous) tuple: each field is an ordinary array
argument, resolved by name at compile time (no boxing, no indirection in the loops); kernels
that take it are cached on disk like any other (``cache=True``, which a jitclass cannot be);
it needs no type registration or proxy class; and it is immutable: a field cannot be rebound
to another array behind a compiled kernel's back, while the arrays themselves are updated in
place. From Python a bundle is an ordinary tuple of numpy arrays.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


@njit(cache=True)
def stimulus_tension(V, T_max, S_m, x_off, y_off):
    """Active tension of eq. (3) at motor-neuron voltage ``V`` [mV], clipped at >= 0.

    T_max / (1 + exp(S_m·(x_off − V))) + y_off, with S_m in 1/mV, x_off in mV, and T_max,
    y_off and the result in one force unit (dyn in the body code).
    """
    t = T_max / (1.0 + math.exp(S_m * (x_off - V))) + y_off
    return t if t > 0.0 else 0.0


@njit(cache=True)
def _length_and_slope(q, pr, cr0, ax):
    """(L, dL/dq) of one muscle at joint angle q; pr, cr0, ax are 3-vectors."""
    x, y, z = ax[0], ax[1], ax[2]
    cq, sq = math.cos(q), math.sin(q)
    t = 1.0 - cq
    vx, vy, vz = cr0[0], cr0[1], cr0[2]
    # Rodrigues: R v = v cos + (a × v) sin + a (a·v)(1 - cos)
    adv = x * vx + y * vy + z * vz
    cx_ = y * vz - z * vy
    cy_ = z * vx - x * vz
    cz_ = x * vy - y * vx
    rx = vx * cq + cx_ * sq + x * adv * t
    ry = vy * cq + cy_ * sq + y * adv * t
    rz = vz * cq + cz_ * sq + z * adv * t
    dx, dy, dz = rx - pr[0], ry - pr[1], rz - pr[2]
    L = math.sqrt(dx * dx + dy * dy + dz * dz)
    # d(c)/dq = a × (c - o) = a × r
    ux = y * rz - z * ry
    uy = z * rx - x * rz
    uz = x * ry - y * rx
    slope = (dx * ux + dy * uy + dz * uz) / L if L > 0.0 else 0.0
    return L, slope


@njit(cache=True)
def muscle_lengths(q, joint, pr, cr0, axis, length, dldq):
    """Fill ``length`` and ``dldq`` (n) for muscles whose joint index is ``joint`` (n)."""
    for m in range(joint.shape[0]):
        L, s = _length_and_slope(q[joint[m]], pr[m], cr0[m], axis[m])
        length[m] = L
        dldq[m] = s


class MuscleParams(NamedTuple):
    """Constants of n muscles, one entry per muscle, in body units (module docstring)."""

    joint: np.ndarray  # int64 (n,): index of the muscle's joint in the joint vector
    pr: np.ndarray  # (n, 3) cm: parent attachment relative to the joint origin, parent frame
    cr0: np.ndarray  # (n, 3) cm: child attachment at q = 0 relative to the joint origin
    axis: np.ndarray  # (n, 3): unit joint axis, parent frame
    k_se: np.ndarray  # dyn/cm: series-elastic stiffness
    k_pe: np.ndarray  # dyn/cm: parallel-elastic stiffness
    b: np.ndarray  # dyn·s/cm: damping
    l_width: np.ndarray  # cm: width of the length-tension curve
    T_max: np.ndarray  # dyn: largest stimulus tension
    S_m: np.ndarray  # 1/mV: steepness of the stimulus-tension sigmoid
    x_off: np.ndarray  # mV: its midpoint
    y_off: np.ndarray  # dyn: its offset
    L_rest: np.ndarray  # cm: rest length


class MuscleState(NamedTuple):
    """State and per-step outputs of n muscles (one entry per muscle)."""

    T: np.ndarray  # dyn: internal tension (the state of eq. 1)
    tension: np.ndarray  # dyn: output tension clip(T, 0, ∞)
    length: np.ndarray  # cm
    speed: np.ndarray  # cm/s: lengthening speed
    dldq: np.ndarray  # cm/rad: dL/dq (minus the moment arm)
    activation: np.ndarray  # dyn: A of eq. 2


class PassiveParams(NamedTuple):
    """Constants of n passive spring-dampers (eq. 4) on muscle lines, in body units."""

    joint: np.ndarray  # int64 (n,): joint index
    pr: np.ndarray  # (n, 3) cm, as MuscleParams
    cr0: np.ndarray  # (n, 3) cm
    axis: np.ndarray  # (n, 3)
    k_pass: np.ndarray  # dyn/cm: spring stiffness
    c_pass: np.ndarray  # dyn·s/cm: damping
    x_rest: np.ndarray  # cm: spring rest length


class JointTorques(NamedTuple):
    """Per-joint arrays of the fused body step (n joints): outputs and the damper's inputs."""

    muscle: np.ndarray  # dyn·cm: torques of the muscles
    passive: np.ndarray  # dyn·cm: torques of the passive springs and the implicit damper
    damp: np.ndarray  # dyn·cm: torques of the implicit damper alone
    total: np.ndarray  # dyn·cm: muscle + passive, the torques sent to the engine
    c_joint: np.ndarray  # dyn·cm·s: joint-space damping coefficients c_pass·(dL/dq)²
    D: np.ndarray  # (n, n) dyn·cm·s: effective damping matrix (implicit_damper_matrix)


MUSCLE_FIELDS = MuscleParams._fields[4:]  # the Hill parameters, after the geometry
PASSIVE_FIELDS = PassiveParams._fields[4:]


@njit(cache=True)
def muscle_step(q, qd, V, dt, m, s, tau):
    """Advance all muscles by ``dt`` (s) and add their joint torques (dyn·cm) into ``tau``.

    Inputs: joint angles ``q`` (rad) and speeds ``qd`` (rad/s), per joint; motor-neuron voltage
    ``V`` (mV, per muscle); ``m`` a :class:`MuscleParams`. ``s`` (:class:`MuscleState`) is
    updated in place: internal tension ``T`` and the outputs ``tension`` (clipped >= 0, after
    the update), ``length``, ``speed`` (lengthening), ``dldq`` and ``activation`` (A of eq. 2).
    ``tau`` (per joint) is accumulated, not cleared.
    """
    for i in range(m.joint.shape[0]):
        j = m.joint[i]
        L, sl = _length_and_slope(q[j], m.pr[i], m.cr0[i], m.axis[i])
        xdot = sl * qd[j]
        dx = L - m.L_rest[i]
        tl = 1.0 - (dx * dx) / (m.l_width[i] * m.l_width[i])
        if tl < 0.0:
            tl = 0.0
        A = tl * stimulus_tension(V[i], m.T_max[i], m.S_m[i], m.x_off[i], m.y_off[i])
        ks = m.k_se[i]
        kp = m.k_pe[i]
        T_ss = ks / (ks + kp) * (kp * dx + m.b[i] * xdot + A)
        decay = math.exp(-dt * (ks + kp) / m.b[i])
        Tn = T_ss + (s.T[i] - T_ss) * decay
        s.T[i] = Tn
        out = Tn if Tn > 0.0 else 0.0
        s.tension[i] = out
        s.length[i] = L
        s.speed[i] = xdot
        s.dldq[i] = sl
        s.activation[i] = A
        tau[j] -= out * sl


@njit(cache=True)
def passive_step(q, qd, p, tau, c_joint, t_pass):
    """Passive springs and dampers ``p`` (:class:`PassiveParams`) at joint angles ``q`` (rad).

    The spring torque (dyn·cm) is added into ``tau`` (explicit); the damper is returned as the
    joint-space coefficient ``c_joint[joint] = c_pass·(dL/dq)²`` (dyn·cm·s), to be applied
    implicitly; ``t_pass`` (per element) gets the spring tension k_pass·(L - x_rest) (dyn).
    """
    for e in range(p.joint.shape[0]):
        j = p.joint[e]
        L, sl = _length_and_slope(q[j], p.pr[e], p.cr0[e], p.axis[e])
        f = p.k_pass[e] * (L - p.x_rest[e])
        t_pass[e] = f
        tau[j] -= f * sl
        c_joint[j] = p.c_pass[e] * sl * sl


@njit(cache=True)
def body_torques(q, qd, V, dt, m, ms, p, p_tension, jt):
    """One physics step of every muscle, passive element and the implicit damper, fused.

    ``m``/``ms``: :class:`MuscleParams`/:class:`MuscleState` (updated); ``p``:
    :class:`PassiveParams` with spring tensions written to ``p_tension``; ``jt``:
    :class:`JointTorques` (its ``D`` and the state are read, the torques written). Same
    arithmetic as :func:`muscle_step`, :func:`passive_step` and :func:`apply_damper` called in
    that order: ``jt.total`` = muscle + spring + damper torques (dyn·cm). Returns the energy
    the damper removes over the step (erg).
    """
    n = q.shape[0]
    for j in range(n):
        jt.muscle[j] = 0.0
        jt.passive[j] = 0.0
        jt.damp[j] = 0.0
    muscle_step(q, qd, V, dt, m, ms, jt.muscle)
    passive_step(q, qd, p, jt.passive, jt.c_joint, p_tension)
    apply_damper(jt.D, qd, jt.damp)
    power = 0.0
    for j in range(n):
        power += jt.damp[j] * qd[j]
        jt.passive[j] += jt.damp[j]
        jt.total[j] = jt.muscle[j] + jt.passive[j]
    return -power * dt


@njit(cache=True)
def apply_damper(D, qd, tau):
    """Subtract the damper torques D·q̇ from ``tau`` in place (D dense n x n [dyn·cm·s],
    q̇ [rad/s], torques [dyn·cm])."""
    n = qd.shape[0]
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += D[i, k] * qd[k]
        tau[i] -= acc


def implicit_damper_matrix(M: np.ndarray, c: np.ndarray, dt: float) -> np.ndarray:
    """Effective damping D = C·(M + dt·C)⁻¹·M of the backward-Euler step of M·q̈ = -C·q̇.

    Applying τ = -D·q̇ explicitly reproduces the implicit damper: the velocity after one step
    under damping alone is (M + dt·C)⁻¹·M·q̇, which never overshoots, for any C and dt. For
    dt·C ≪ M it tends to C.
    """
    C = np.diag(c)
    return C @ np.linalg.solve(M + dt * C, M)


def isometric_tension(k_se, k_pe, dx, A):
    """Steady isometric tension of eq. (1): k_se/(k_se + k_pe)·(k_pe·Δx + A)."""
    return k_se / (k_se + k_pe) * (k_pe * dx + A)


def y_off_for_rest(T_max, S_m, x_off, V_rest):
    """y_off such that T_ce(V_rest) = 0 (paper §2.5.4)."""
    return -T_max / (1.0 + math.exp(S_m * (x_off - V_rest)))


def _view(bundle: str, field: str) -> property:
    """A read-only attribute for one array of a bundle (change values in place, never rebind)."""
    return property(lambda self: getattr(getattr(self, bundle), field), doc=f"``{bundle}.{field}``")


class MuscleSet:
    """Arrays of all muscles of a body (one row per muscle), in body units.

    ``joint`` indexes the actuated-joint vector. Attachment geometry is given as ``pr``, ``cr0``
    and ``axis`` (see the module docstring); use :func:`geometry_from_points` to build them from
    attachment points in link frames. The arrays live in two bundles, :attr:`params`
    (:class:`MuscleParams`) and :attr:`state` (:class:`MuscleState`); each field is also a
    read-only attribute (``ms.T_max``, ``ms.tension``): change values in place
    (``ms.T_max[:] = ...``).
    """

    FIELDS = MUSCLE_FIELDS
    STATE = MuscleState._fields

    def __init__(self, names, joint, pr, cr0, axis, **params):
        self.names = list(names)
        n = len(self.names)
        self.params = MuscleParams(
            np.ascontiguousarray(joint, dtype=np.int64),
            np.ascontiguousarray(pr, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(cr0, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(axis, dtype=np.float64).reshape(n, 3),
            *(np.array(params[f], dtype=np.float64).reshape(n) for f in self.FIELDS),
        )
        self.state = MuscleState(*(np.zeros(n) for _ in self.STATE))
        self.state.length[:] = self.params.L_rest

    def __len__(self) -> int:
        return len(self.names)

    def rest_lengths(self, q) -> np.ndarray:
        """Muscle lengths (cm) at joint angles ``q`` (rad)."""
        L = np.zeros(len(self))
        s = np.zeros(len(self))
        m = self.params
        muscle_lengths(np.asarray(q, dtype=np.float64), m.joint, m.pr, m.cr0, m.axis, L, s)
        return L

    def step(self, q, qd, V, dt, tau) -> None:
        """:func:`muscle_step` of these muscles: ``dt`` in s, torques added into ``tau``."""
        muscle_step(q, qd, V, dt, self.params, self.state, tau)

    def elastic_energy(self) -> float:
        """Energy stored in the series and parallel springs: T²/2k_se + k_pe(Δx - T/k_se)²/2."""
        x_se = self.T / self.k_se
        return float(
            np.sum(0.5 * self.k_se * x_se**2 + 0.5 * self.k_pe * (self.length - self.L_rest - x_se) ** 2)
        )


class PassiveSet:
    """Passive spring-dampers (eq. 4), one per actuated joint, on the flexor's line.

    The constants are the bundle :attr:`params` (:class:`PassiveParams`), each field also a
    read-only attribute; ``tension`` holds the spring tensions (dyn) of the last step.
    """

    def __init__(self, joint, pr, cr0, axis, k_pass, c_pass, x_rest):
        n = len(joint)
        self.params = PassiveParams(
            np.ascontiguousarray(joint, dtype=np.int64),
            np.ascontiguousarray(pr, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(cr0, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(axis, dtype=np.float64).reshape(n, 3),
            np.array(k_pass, dtype=np.float64).reshape(n),
            np.array(c_pass, dtype=np.float64).reshape(n),
            np.array(x_rest, dtype=np.float64).reshape(n),
        )
        self.tension = np.zeros(n)

    def step(self, q, qd, tau, c_joint) -> None:
        """:func:`passive_step`: spring torques into ``tau``, damping coefficients into ``c_joint``."""
        passive_step(q, qd, self.params, tau, c_joint, self.tension)

    def energy(self, q) -> float:
        """Energy stored in the passive springs at joint angles ``q`` (erg)."""
        p = self.params
        L = np.zeros(len(p.joint))
        s = np.zeros(len(p.joint))
        muscle_lengths(np.asarray(q, dtype=np.float64), p.joint, p.pr, p.cr0, p.axis, L, s)
        return float(np.sum(0.5 * p.k_pass * (L - p.x_rest) ** 2))


for _f in MuscleParams._fields:
    setattr(MuscleSet, _f, _view("params", _f))
for _f in MuscleState._fields:
    setattr(MuscleSet, _f, _view("state", _f))
for _f in PassiveParams._fields:
    setattr(PassiveSet, _f, _view("params", _f))
del _f


def geometry_from_points(joint_xyz, joint_rot, joint_axis, parent_point, child_point):
    """(pr, cr0, axis) of one muscle from URDF joint data and attachment points.

    ``parent_point`` is in the parent link frame, ``child_point`` in the child link frame;
    ``joint_xyz``/``joint_rot`` place the child frame in the parent frame at q = 0 and
    ``joint_axis`` is in the child (joint) frame.
    """
    xyz = np.asarray(joint_xyz, dtype=float)
    rot = np.asarray(joint_rot, dtype=float)
    pr = np.asarray(parent_point, dtype=float) - xyz
    cr0 = rot @ np.asarray(child_point, dtype=float)
    axis = rot @ np.asarray(joint_axis, dtype=float)
    return pr, cr0, axis / np.linalg.norm(axis)
