"""The single-joint tuning rig: PI controller network + one joint with two Hill muscles.

Fast inner loop (:meth:`Rig1DOF.run`): the body is held, the joint's distal chain is rigid
(inertia I_eff about the axis, the same as for the damping), gravity acts on the distal chain's
centre of mass, the passive spring-damper and both muscles act through the mapping's
attachment geometry, with the body's own numba kernels (``muscle_step``, ``passive_step`` of
sns_compiler.body.muscles) and the network's own kernel (``run_steps`` of sns_compiler.kernel)
called from one compiled loop, which takes its arrays in the same named bundles as those kernels
(NamedTuples of arrays, sns_compiler.body.muscles explains the choice) plus its own
:class:`RigControl`, :class:`RigJoint` and :class:`RigTrace`. Physics as PyBullet does it
(semi-implicit Euler), the damper implicit (backward Euler, as the body's world). The body
leg rig (``body_rig``) validates the tuned parameters.

Network: the library's ``pi_controller`` template (networks/lib/pi_controller.yaml) with
theta_min/theta_max = the joint limits (I = A·θ + B over the range), g_int = 10 nS (paper
§2.5.5); its gain synapses (error → MN: G_syn,P; integral neuron → MN: G_syn,I) are set
directly in the compiled network's synapse arrays so that one compilation serves all
evaluations. mn_pos drives the extensor (raises θ), mn_neg the flexor.

Reference (the same for every joint; x = fraction of the joint range): hold at the rest posture
for 0.05 s (not scored), then steps to x = 0.25, 0.75, 0.40, 0.60, each held 0.15 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import fileio
from ..body.muscles import MuscleParams, MuscleState, PassiveParams, muscle_step, passive_step
from ..kernel import StepInputs, net_arrays, run_steps, state_arrays
from ..resources import library_dir as _library_dir
from .metrics import StepMetrics, step_metrics

LIB = _library_dir() / "pi_controller.yaml"
"""The library's PI controller template the rig compiles."""
LEVELS = (0.25, 0.75, 0.40, 0.60)
"""Reference steps, as fractions of the joint range, in order."""
HOLD = 0.05  # s
"""Time [s] at the rest posture before the first step (not scored)."""
STEP = 0.15  # s
"""Time [s] each reference step is held (the scoring window of each step)."""
G_INT = 0.01  # µS (10 nS)
"""Default integrator gain g_int [µS] (10 nS, SimRoach2 paper §2.5.5)."""


@dataclass
class JointSpec:
    """Everything the rig needs about one joint, in body units (cm, g, s, dyn) and mV/nA/ms."""

    name: str
    lower: float
    upper: float
    rest: float  # rad
    inertia: float  # g·cm²
    pr: np.ndarray  # (2, 3) flexor, extensor (parent frame, relative to the joint)
    cr0: np.ndarray
    axis: np.ndarray  # (3,)
    L_rest: np.ndarray  # (2,)
    l_width: np.ndarray
    k_se: float
    k_pe: float
    b: float
    S_m: float
    x_off: float
    k_pass: float
    c_pass: float
    x_rest: float
    T_max0: np.ndarray  # (2,) start values: flexor, extensor (dyn)
    grav_q: np.ndarray  # grid of angles
    grav_tau: np.ndarray  # gravity torque on the distal chain (dyn·cm)
    dt_physics: float = 1e-4  # s
    dt_neural: float = 0.05  # ms
    meta: dict = field(default_factory=dict)
    pi_params: dict = field(default_factory=dict)  # extra pi_controller template parameters


def reference(spec: JointSpec) -> tuple[np.ndarray, list[tuple[float, float, float]]]:
    """θ_cmd per physics step and the scored steps (t0, r_prev, r)."""
    dt = spec.dt_physics
    n = int(round((HOLD + STEP * len(LEVELS)) / dt))
    t = np.arange(n) * dt
    span = spec.upper - spec.lower
    cmd = np.full(n, spec.rest)
    steps = []
    prev = spec.rest
    for k, x in enumerate(LEVELS):
        t0 = HOLD + k * STEP
        r = spec.lower + x * span
        cmd[t >= t0 - 1e-12] = r
        steps.append((t0, prev, r))
        prev = r
    return cmd, steps


LIB_FILES = ("pi_controller.yaml", "integrator.yaml")
"""The library files a snapshot of the PI template holds (the template and what it imports)."""
_MATERIALIZED: dict[int, Path] = {}


def library_snapshot() -> dict[str, str]:
    """The texts of the PI template and what it imports, frozen once per tuning run so that an edit
    of networks/lib during a run cannot change (or break) joints half way. The working copy is
    used if it compiles, else the last committed version (git HEAD)."""
    import subprocess

    snap = {n: (LIB.parent / n).read_text(encoding="utf-8") for n in LIB_FILES}
    try:
        PINetwork(-1.0, 1.0, lib=materialize(snap))
        return snap
    except Exception:  # noqa: BLE001 - any compile problem of a half-edited library
        root = LIB.parents[2]
        head = {}
        for n in LIB_FILES:
            cmd = ["git", "show", f"HEAD:networks/lib/{n}"]
            head[n] = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=True).stdout
        return head


def materialize(snap: dict[str, str]) -> Path:
    """Write a snapshot to a per-process temporary directory; returns the template file."""
    import tempfile

    key = hash(tuple(sorted(snap.items())))
    if key not in _MATERIALIZED:
        d = Path(tempfile.mkdtemp(prefix="sns_design_lib_"))
        for n, text in snap.items():
            fileio.atomic_write_text(d / n, text)
        _MATERIALIZED[key] = d / LIB_FILES[0]
    return _MATERIALIZED[key]


class PINetwork:
    """The compiled pi_controller for one joint with settable G_syn,P / G_syn,I / g_int."""

    def __init__(
        self, lower: float, upper: float, dt: float = 0.05, lib: Path | None = None, extra: dict | None = None
    ):
        from ..simulator import Simulator
        from ..testing import Harness

        self.h = Harness.template(
            lib or LIB,
            "pi_controller",
            params={"theta_min": lower, "theta_max": upper, **(extra or {})},
            dt=dt,
        )
        net = self.net = self.h.net
        self.sim = Simulator(net, dt)
        ix = self.h.index
        self.i_cp, self.i_pp = ix("cp"), ix("pp")
        self.i_pos, self.i_neg = ix("mn_pos"), ix("mn_neg")
        self.i_int_pos, self.i_int_neg = ix("int_pos"), ix("int_neg")
        err = {ix("err_pos"), ix("err_neg")}
        intn = {self.i_int_pos, self.i_int_neg}
        # the perceived-position neuron's own G_m and the template's R (the angle map
        # I = A·θ + B of pi_controller, A = G_m·R/(θmax − θmin))
        from ..kernel import NRN_GM
        from ..units import parse_quantity

        R = parse_quantity(str((extra or {}).get("R", "20 mV")), "voltage").value
        self.A = angle_gain(lower, upper, R=R, G_m=float(net.nrn[NRN_GM, self.i_pp]))
        self.P, self.I, self.INT = [], [], []
        targets = {self.i_pos, self.i_neg, ix("int.u1"), ix("int.u2")}
        for post in targets:
            for s in range(net.indptr[post], net.indptr[post + 1]):
                pre = int(net.cls_pre[net.syn_cls[s]])
                E = net.syn_w[1, s] / net.syn_w[0, s]
                if post in (self.i_pos, self.i_neg) and pre in err:
                    self.P.append((s, E))
                elif post in (self.i_pos, self.i_neg) and pre in intn:
                    self.I.append((s, E))
                elif pre in err:
                    self.INT.append((s, E))
        assert len(self.P) == 2 and len(self.I) == 2 and len(self.INT) == 2, (self.P, self.I, self.INT)
        self.syn_w0 = net.syn_w.copy()

    def set_gains(self, G_P: float, G_I: float, g_int: float = G_INT) -> np.ndarray:
        """Synapse weights of the compiled network with the three gains set (the network is not
        changed; assign the result to ``net.syn_w``).

        Args:
            G_P: conductance [µS] of the error → motor-neuron synapses (proportional gain).
            G_I: conductance [µS] of the integral → motor-neuron synapses (integral gain).
            g_int: conductance [µS] of the error → integrator synapses.

        Returns:
            A copy of the compiled ``syn_w`` (rows g_max [µS], g_max·E_syn [nA]) with those six
            synapses' g_max replaced and their reversal potentials kept.
        """
        w = self.syn_w0.copy()
        for group, g in ((self.P, G_P), (self.I, G_I), (self.INT, g_int)):
            for s, E in group:
                w[0, s] = g
                w[1, s] = g * E
        return w


def angle_gain(lower: float, upper: float, R: float = 20.0, G_m: float = 1.0) -> float:
    """A of I = A·θ + B (nA/rad), as pi_controller's angle_to_current: G_m·R/(θmax − θmin)."""
    return G_m * R / (upper - lower)


class RigControl(NamedTuple):
    """The scalars of the rig's loop.

    Attributes:
        sub: neural steps per physics step.
        dt_n: neural step [ms].
        dt_p: physics step [s].
        A: gain [nA/rad] of the angle map I = A·θ (plus the perceived-position neuron's bias).
        i_cp: index of the commanded-position neuron.
        i_pp: index of the perceived-position neuron.
        i_pos: index of the extensor's motor neuron.
        i_neg: index of the flexor's motor neuron.
    """

    sub: int  # neural steps per physics step
    dt_n: float  # ms: neural step
    dt_p: float  # s: physics step
    A: float  # nA/rad: the angle map I = A·θ (+ the perceived-position neuron's bias)
    i_cp: int  # commanded-position neuron
    i_pp: int  # perceived-position neuron
    i_pos: int  # motor neuron of the extensor
    i_neg: int  # motor neuron of the flexor


class RigJoint(NamedTuple):
    """The held joint's rigid distal chain.

    Attributes:
        inertia: moment of inertia [g·cm²] about the joint axis.
        grav_q: grid of joint angles [rad].
        grav_tau: gravity torque [dyn·cm] on the distal chain at ``grav_q``.
        q0: start angle [rad].
    """

    inertia: float  # g·cm² about the joint axis
    grav_q: np.ndarray  # rad: grid of joint angles
    grav_tau: np.ndarray  # dyn·cm: gravity torque on the distal chain at grav_q
    q0: float  # rad: start angle


class RigTrace(NamedTuple):
    """What the loop records per physics step (NaN from a blow-up on).

    Attributes:
        q: joint angle [rad].
        pos: extensor motor-neuron voltage [mV].
        neg: flexor motor-neuron voltage [mV].
    """

    q: np.ndarray  # rad: joint angle
    pos: np.ndarray  # mV: extensor motor neuron
    neg: np.ndarray  # mV: flexor motor neuron


@njit(cache=True)
def _loop(cmd, c, net, st, inp, mus, mst, pas, joint, out):
    """Run the rig over the commanded angles ``cmd`` (rad, one per physics step): per step the
    network's ``c.sub`` neural steps (``net``, ``st``, ``inp``: the kernel's bundles, see
    :func:`sns_compiler.kernel.run_steps`) with the sensed and commanded angles held, then both
    muscles (``mus``/``mst``: :class:`sns_compiler.body.muscles.MuscleParams`/``MuscleState``,
    flexor then extensor), the passive element ``pas``, gravity and the semi-implicit Euler step
    of the joint (implicit damper); results into ``out`` (:class:`RigTrace`)."""
    qa = np.array([joint.q0])
    qda = np.zeros(1)
    Vm = np.zeros(2)
    tau = np.zeros(1)
    cj = np.zeros(1)
    tp = np.zeros(1)
    V, I_ext = st.V, st.I_ext
    dt_p = c.dt_p
    inertia = joint.inertia
    n = cmd.shape[0]
    for k in range(n):
        I_ext[c.i_pp] = c.A * qa[0]
        I_ext[c.i_cp] = c.A * cmd[k]
        run_steps(c.sub, c.dt_n, net, st, inp, 1, 0)
        Vm[0] = V[c.i_neg]
        Vm[1] = V[c.i_pos]
        tau[0] = 0.0
        muscle_step(qa, qda, Vm, dt_p, mus, mst, tau)
        passive_step(qa, qda, pas, tau, cj, tp)
        tau[0] += np.interp(qa[0], joint.grav_q, joint.grav_tau)
        qda[0] = (inertia * qda[0] + dt_p * tau[0]) / (inertia + dt_p * cj[0])
        qa[0] += dt_p * qda[0]
        if not (abs(qa[0]) < 50.0):
            for r in range(k, n):
                out.q[r] = math.nan
            return
        out.q[k] = qa[0]
        out.pos[k] = Vm[1]
        out.neg[k] = Vm[0]


class Rig1DOF:
    """Evaluate parameter sets on one joint (1-DOF model)."""

    def __init__(self, spec: JointSpec, lib: Path | None = None):
        self.spec = spec
        self.pi = PINetwork(spec.lower, spec.upper, spec.dt_neural, lib, spec.pi_params)
        self.A = self.pi.A
        self.cmd, self.steps = reference(spec)
        self.sub = int(round(spec.dt_physics * 1000.0 / spec.dt_neural))
        self.t = np.arange(len(self.cmd)) * spec.dt_physics
        self.n_eval = 0
        # no input channels, no recording: the loop senses and commands through I_ext
        self._inputs = StepInputs(np.zeros((1, 0)), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64),
                                  np.zeros(0, dtype=np.int64), np.zeros((0, 0)))  # fmt: skip

    def run(self, G_P: float, G_I: float, T_ext: float, T_flx: float, g_int: float = G_INT):
        """(t (s), θ (rad), V_ext, V_flx (mV)) per physics step for the gains G_P, G_I (µS),
        g_int (µS) and the muscles' T_max T_ext, T_flx (dyn); θ is NaN from a blow-up on."""
        from .muscles import y_off_for

        s = self.spec
        pi = self.pi
        net = pi.net
        sim = pi.sim
        sim.reset()
        I_ext = np.zeros(net.n_neurons)
        st = state_arrays(sim._V.copy(), sim.h.copy(), sim.m.copy(), I_ext, net.cls_pre.shape[0])
        w = pi.set_gains(G_P, G_I, g_int)
        arrays = net_arrays(net.nrn, net.cls_pre, net.cls_par, net.indptr, net.syn_cls, w, net.nap_idx,
                            net.nap_par)  # fmt: skip
        n = len(self.cmd)
        out = RigTrace(np.zeros(n), np.zeros(n), np.zeros(n))
        T_max = np.array([T_flx, T_ext], dtype=float)
        y_off = np.array([y_off_for(x, s.S_m, s.x_off) for x in T_max])
        two = np.ones(2)
        ctl = RigControl(self.sub, s.dt_neural, s.dt_physics, self.A, pi.i_cp, pi.i_pp, pi.i_pos, pi.i_neg)
        mus = MuscleParams(np.zeros(2, dtype=np.int64), s.pr, s.cr0, np.vstack([s.axis, s.axis]),
                           two * s.k_se, two * s.k_pe, two * s.b, s.l_width, T_max, two * s.S_m,
                           two * s.x_off, y_off, s.L_rest)  # fmt: skip
        mst = MuscleState(*(np.zeros(2) for _ in MuscleState._fields))
        pas = PassiveParams(np.zeros(1, dtype=np.int64), s.pr[:1], s.cr0[:1], s.axis[None],
                            np.array([s.k_pass]), np.array([s.c_pass]), np.array([s.x_rest]))  # fmt: skip
        joint = RigJoint(float(s.inertia), s.grav_q, s.grav_tau, float(s.rest))
        _loop(self.cmd, ctl, arrays, st, self._inputs, mus, mst, pas, joint, out)
        self.n_eval += 1
        return self.t, out.q, out.pos, out.neg

    def metrics(self, q: np.ndarray) -> list[StepMetrics]:
        """Rise time, overshoot and settling time of each reference step of a run's joint angle
        ``q`` [rad] (one per physics step, as ``run`` returns it); see ``score``."""
        return score(self.t, q, self.steps)


def score(t, q, steps) -> list[StepMetrics]:
    """Metrics of each reference step of a response.

    Args:
        t: time [s] of each sample.
        q: joint angle [rad] of each sample.
        steps: the scored steps ``(t0, r_prev, r)`` as ``reference`` returns them.

    Returns:
        One ``StepMetrics`` per step, each over the ``STEP`` window after its start; a response
        that is not finite anywhere (a blow-up) scores the penalty rise = settling = 2·STEP and
        overshoot 1000 % for every step.
    """
    if not np.all(np.isfinite(q)):
        return [StepMetrics(2 * STEP, 1000.0, 2 * STEP) for _ in steps]
    return [step_metrics(t, q, t0, rp, r, STEP) for t0, rp, r in steps]
