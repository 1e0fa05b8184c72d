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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def stimulus_tension(V, T_max, S_m, x_off, y_off):
    """Eq. (3), clipped at >= 0."""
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


@njit(cache=True)
def muscle_step(
    q,
    qd,
    V,
    dt,
    joint,
    pr,
    cr0,
    axis,
    k_se,
    k_pe,
    b,
    l_width,
    T_max,
    S_m,
    x_off,
    y_off,
    L_rest,
    T,
    tension,
    length,
    speed,
    dldq,
    activation,
    tau,
):
    """Advance all muscles by ``dt`` and add their joint torques into ``tau``.

    Inputs: joint angles ``q`` and speeds ``qd`` (per joint), motor-neuron voltage ``V`` (per
    muscle). State: internal tension ``T`` (per muscle, updated in place). Outputs (per muscle):
    ``tension`` (clipped >= 0, after the update), ``length``, ``speed`` (lengthening), ``dldq``,
    ``activation`` (A of eq. 2). ``tau`` (per joint) is accumulated, not cleared.
    """
    for m in range(joint.shape[0]):
        j = joint[m]
        L, s = _length_and_slope(q[j], pr[m], cr0[m], axis[m])
        xdot = s * qd[j]
        dx = L - L_rest[m]
        tl = 1.0 - (dx * dx) / (l_width[m] * l_width[m])
        if tl < 0.0:
            tl = 0.0
        A = tl * stimulus_tension(V[m], T_max[m], S_m[m], x_off[m], y_off[m])
        ks = k_se[m]
        kp = k_pe[m]
        T_ss = ks / (ks + kp) * (kp * dx + b[m] * xdot + A)
        decay = math.exp(-dt * (ks + kp) / b[m])
        Tn = T_ss + (T[m] - T_ss) * decay
        T[m] = Tn
        out = Tn if Tn > 0.0 else 0.0
        tension[m] = out
        length[m] = L
        speed[m] = xdot
        dldq[m] = s
        activation[m] = A
        tau[j] -= out * s


@njit(cache=True)
def passive_step(q, qd, joint, pr, cr0, axis, k_pass, c_pass, x_rest, tau, c_joint, t_pass):
    """Passive spring (explicit, added into ``tau``) and damper (as joint-space coefficient
    ``c_joint[joint] = c_pass·(dL/dq)²``, to be applied implicitly); ``t_pass`` gets the spring
    tension k_pass·(L - x_rest) (the damper part is left to the implicit step)."""
    for e in range(joint.shape[0]):
        j = joint[e]
        L, s = _length_and_slope(q[j], pr[e], cr0[e], axis[e])
        f = k_pass[e] * (L - x_rest[e])
        t_pass[e] = f
        tau[j] -= f * s
        c_joint[j] = c_pass[e] * s * s


@njit(cache=True)
def body_torques(
    q, qd, V, dt,
    m_joint, m_pr, m_cr0, m_axis, m_par, m_state,
    p_joint, p_pr, p_cr0, p_axis, p_par, p_tension,
    D, c_joint, tau_muscle, tau_passive, tau_damp, tau,
):  # fmt: skip
    """One physics step of every muscle, passive element and the implicit damper, fused.

    ``m_par`` rows are :attr:`MuscleSet.FIELDS`; ``m_state`` rows are T, tension, length,
    speed, dL/dq, activation (:attr:`MuscleSet.STATE`); ``p_par`` rows are k_pass, c_pass,
    x_rest. Same arithmetic as :func:`muscle_step`, :func:`passive_step` and
    :func:`apply_damper` called in that order: ``tau`` = muscle + spring + damper torques.
    Returns the energy the damper removes over the step (erg).
    """
    n = q.shape[0]
    for j in range(n):
        tau_muscle[j] = 0.0
        tau_passive[j] = 0.0
        tau_damp[j] = 0.0
    muscle_step(
        q, qd, V, dt, m_joint, m_pr, m_cr0, m_axis,
        m_par[0], m_par[1], m_par[2], m_par[3], m_par[4], m_par[5], m_par[6], m_par[7], m_par[8],
        m_state[0], m_state[1], m_state[2], m_state[3], m_state[4], m_state[5], tau_muscle,
    )  # fmt: skip
    passive_step(q, qd, p_joint, p_pr, p_cr0, p_axis, p_par[0], p_par[1], p_par[2], tau_passive,
                 c_joint, p_tension)
    apply_damper(D, qd, tau_damp)
    power = 0.0
    for j in range(n):
        power += tau_damp[j] * qd[j]
        tau_passive[j] += tau_damp[j]
        tau[j] = tau_muscle[j] + tau_passive[j]
    return -power * dt


@njit(cache=True)
def apply_damper(D, qd, tau):
    """tau -= D @ qd (D dense n x n)."""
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


class MuscleSet:
    """Arrays of all muscles of a body (one row per muscle), in body units.

    ``joint`` indexes the actuated-joint vector. Attachment geometry is given as ``pr``, ``cr0``
    and ``axis`` (see the module docstring); use :func:`geometry_from_points` to build them from
    attachment points in link frames.
    """

    FIELDS = ("k_se", "k_pe", "b", "l_width", "T_max", "S_m", "x_off", "y_off", "L_rest")
    STATE = ("T", "tension", "length", "speed", "dldq", "activation")

    def __init__(self, names, joint, pr, cr0, axis, **params):
        self.names = list(names)
        n = len(self.names)
        self.joint = np.ascontiguousarray(joint, dtype=np.int64)
        self.pr = np.ascontiguousarray(pr, dtype=np.float64).reshape(n, 3)
        self.cr0 = np.ascontiguousarray(cr0, dtype=np.float64).reshape(n, 3)
        self.axis = np.ascontiguousarray(axis, dtype=np.float64).reshape(n, 3)
        # parameters and state live in two packed arrays (one row each) for the fused step;
        # the named attributes are views of their rows: change values in place
        # (``ms.T_max[:] = ...``), never rebind them
        self.par = np.zeros((len(self.FIELDS), n))
        for i, f in enumerate(self.FIELDS):
            self.par[i] = np.asarray(params[f], dtype=np.float64).reshape(n)
            setattr(self, f, self.par[i])
        self.state = np.zeros((len(self.STATE), n))
        for i, f in enumerate(self.STATE):
            setattr(self, f, self.state[i])
        self.length[:] = self.L_rest

    def __len__(self) -> int:
        return len(self.names)

    def rest_lengths(self, q) -> np.ndarray:
        """Muscle lengths at joint angles ``q``."""
        L = np.zeros(len(self))
        s = np.zeros(len(self))
        muscle_lengths(np.asarray(q, dtype=np.float64), self.joint, self.pr, self.cr0, self.axis, L, s)
        return L

    def step(self, q, qd, V, dt, tau):
        muscle_step(
            q,
            qd,
            V,
            dt,
            self.joint,
            self.pr,
            self.cr0,
            self.axis,
            self.k_se,
            self.k_pe,
            self.b,
            self.l_width,
            self.T_max,
            self.S_m,
            self.x_off,
            self.y_off,
            self.L_rest,
            self.T,
            self.tension,
            self.length,
            self.speed,
            self.dldq,
            self.activation,
            tau,
        )

    def elastic_energy(self) -> float:
        """Energy stored in the series and parallel springs: T²/2k_se + k_pe(Δx - T/k_se)²/2."""
        x_se = self.T / self.k_se
        return float(
            np.sum(0.5 * self.k_se * x_se**2 + 0.5 * self.k_pe * (self.length - self.L_rest - x_se) ** 2)
        )


class PassiveSet:
    """Passive spring-dampers (eq. 4), one per actuated joint, on the flexor's line."""

    def __init__(self, joint, pr, cr0, axis, k_pass, c_pass, x_rest):
        n = len(joint)
        self.joint = np.ascontiguousarray(joint, dtype=np.int64)
        self.pr = np.ascontiguousarray(pr, dtype=np.float64).reshape(n, 3)
        self.cr0 = np.ascontiguousarray(cr0, dtype=np.float64).reshape(n, 3)
        self.axis = np.ascontiguousarray(axis, dtype=np.float64).reshape(n, 3)
        self.par = np.zeros((3, n))  # k_pass, c_pass, x_rest (views below)
        self.par[0] = np.asarray(k_pass, dtype=np.float64).reshape(n)
        self.par[1] = np.asarray(c_pass, dtype=np.float64).reshape(n)
        self.par[2] = np.asarray(x_rest, dtype=np.float64).reshape(n)
        self.k_pass, self.c_pass, self.x_rest = self.par[0], self.par[1], self.par[2]
        self.tension = np.zeros(n)

    def step(self, q, qd, tau, c_joint):
        passive_step(
            q,
            qd,
            self.joint,
            self.pr,
            self.cr0,
            self.axis,
            self.k_pass,
            self.c_pass,
            self.x_rest,
            tau,
            c_joint,
            self.tension,
        )

    def energy(self, q) -> float:
        L = np.zeros(len(self.joint))
        s = np.zeros(len(self.joint))
        muscle_lengths(np.asarray(q, dtype=np.float64), self.joint, self.pr, self.cr0, self.axis, L, s)
        return float(np.sum(0.5 * self.k_pass * (L - self.x_rest) ** 2))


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
