"""Body validation rig, on the mapping's engine (MuJoCo or PyBullet): the whole body with its
thorax fixed in the air (3 cm), every leg hanging free; the tuned joint's PI network drives its
two muscles through the mapping's Hill muscles; every other muscle stays at the motor-neuron
rest voltage, so the other joints of the leg are passive (springs, dampers, resting muscles).
Same reference and metrics as the 1-DOF rig."""

from __future__ import annotations

import numpy as np

from ..simulator import Simulator
from .metrics import StepMetrics
from .muscles import y_off_for
from .rig import G_INT, JointSpec, PINetwork, reference, score

BASE_HEIGHT = 3.0  # cm
"""Height [cm] of the fixed thorax's base link frame above the ground."""


def run_body_rig(
    mapping,
    spec: JointSpec,
    rest: dict[str, float],
    G_P: float,
    G_I: float,
    T_ext: float,
    T_flx: float,
    g_int: float = G_INT,
    lib=None,
):
    """(t, θ, V_ext, V_flx) of the joint ``spec.name`` in the body leg rig.

    Runs the rig's reference (see ``rig.reference``) with the PI network's gains set, one
    sample per physics step: t [s], θ [rad] (NaN from a blow-up on: not finite or |θ| > 20 rad),
    the extensor's and flexor's motor-neuron voltages [mV]. The peak tensions [dyn] of flexor
    and extensor are left in ``run_body_rig.last_peak``.

    Args:
        mapping: the loaded body mapping; the tuned joint's muscles get ``T_max`` and the
            ``y_off`` that keeps them at zero tension at ``motor_rest`` written into their
            parameters (the mapping is changed).
        spec: the joint.
        rest: joint name -> rest angle [rad] of every joint (missing: 0).
        G_P: proportional gain [µS].
        G_I: integral gain [µS].
        T_ext: extensor T_max [dyn].
        T_flx: flexor T_max [dyn].
        g_int: integrator gain [µS].
        lib: the PI template file (default the library's).
    """
    for m in mapping.muscles:
        if m.joint == spec.name:
            T = T_ext if m.role == "extensor" else T_flx
            m.params["T_max"] = T
            m.params["y_off"] = y_off_for(T, m.params["S_m"], m.params["x_off"], mapping.motor_rest)
    body = mapping.build_body(fixed_base=True, base_height=BASE_HEIGHT)
    try:
        w = body.world
        q0 = np.array([rest.get(n, 0.0) for n in w.joints])
        w.set_joint_positions(q0)
        j = w.joints.index(spec.name)
        i_f = next(i for i, m in enumerate(mapping.muscles) if m.joint == spec.name and m.role == "flexor")
        i_e = next(i for i, m in enumerate(mapping.muscles) if m.joint == spec.name and m.role == "extensor")
        pi = PINetwork(spec.lower, spec.upper, mapping.dt_neural, lib, spec.pi_params)
        pi.net.syn_w[:] = pi.set_gains(G_P, G_I, g_int)
        # a simulator made after the gains are set: it derives the kernel's arrays (the first
        # synapse of each row apart) from syn_w when it is made, not at every step
        sim = Simulator(pi.net, pi.sim.dt)
        A = pi.A
        cmd, _ = reference(spec)
        sub = mapping.substeps
        V = np.full(len(mapping.muscles), mapping.motor_rest)
        n = len(cmd)
        th, ve, vf = np.zeros(n), np.zeros(n), np.zeros(n)
        peak = np.zeros(2)  # flexor, extensor (dyn)
        for k in range(n):
            q, _ = w.read_joints()
            sim.I_ext[pi.i_pp] = A * q[j]
            sim.I_ext[pi.i_cp] = A * cmd[k]
            sim.advance(sub)
            V[i_f] = sim.V[pi.i_neg]
            V[i_e] = sim.V[pi.i_pos]
            body.step(V)
            q, _ = w.read_joints()
            th[k] = q[j]
            ve[k], vf[k] = V[i_e], V[i_f]
            tens = body.muscles.tension
            peak[0] = max(peak[0], tens[i_f])
            peak[1] = max(peak[1], tens[i_e])
            if not np.isfinite(q[j]) or abs(q[j]) > 20:
                th[k:] = np.nan
                break
        t = np.arange(n) * spec.dt_physics
        run_body_rig.last_peak = peak  # type: ignore[attr-defined]
        return t, th, ve, vf
    finally:
        body.world.close()


def validate(mapping, spec: JointSpec, rest, params: dict, lib=None) -> tuple[list[StepMetrics], tuple]:
    """Score one parameter set in the body leg rig.

    Args:
        mapping: the loaded body mapping (changed as ``run_body_rig`` says).
        spec: the joint.
        rest: joint name -> rest angle [rad].
        params: ``G_P``, ``G_I`` [µS], ``T_ext``, ``T_flx`` [dyn].
        lib: the PI template file (default the library's).

    Returns:
        The metrics of each reference step and the run's (t, θ, V_ext, V_flx) as
        ``run_body_rig`` returns them.
    """
    p = params
    t, th, ve, vf = run_body_rig(mapping, spec, rest, p["G_P"], p["G_I"], p["T_ext"], p["T_flx"], lib=lib)
    _, steps = reference(spec)
    return score(t, th, steps), (t, th, ve, vf)


def refine(mapping, spec: JointSpec, rest, params: dict, evals: int, lib=None):
    """Nelder-Mead in the body rig from ``params`` (the 1-DOF optimum), same normalised
    log space, bounds and acceptance guard as the 1-DOF search, initial simplex 0.05 wide.
    Returns (params, metrics, evaluations)."""
    from scipy.optimize import minimize

    from .metrics import eq8
    from .optimize import OS_LIMIT, OS_PENALTY, _bounds, as_dict, from_u, to_u

    lb = _bounds(spec)
    p0 = np.array([params[k] for k in ("G_P", "G_I", "T_ext", "T_flx")])
    u0 = np.clip(to_u(p0, lb), 0.0, 1.0)
    cache: dict = {}

    def f(u):
        key = tuple(np.round(np.clip(u, 0, 1), 12))
        if key not in cache:
            m, _ = validate(mapping, spec, rest, as_dict(from_u(np.asarray(u), lb)), lib=lib)
            cache[key] = (eq8(m) + OS_PENALTY * sum(max(0.0, x.overshoot - OS_LIMIT) ** 2 for x in m), m)
        return cache[key][0]

    c0 = f(u0)
    best_u, best_c = u0, c0
    if evals >= 6:
        steps = [u0 + 0.05 * np.eye(4)[i] * (1 if u0[i] < 0.9 else -1) for i in range(4)]
        simplex = np.clip(np.vstack([u0] + steps), 0, 1)
        opts = {"initial_simplex": simplex, "maxfev": evals - 1, "xatol": 1e-4, "fatol": 1e-2}
        res = minimize(f, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * 4, options=opts)
        if res.fun < best_c:
            best_u, best_c = np.clip(res.x, 0, 1), float(res.fun)
    key = tuple(np.round(best_u, 12))
    m = (
        cache[key][1]
        if key in cache
        else validate(mapping, spec, rest, as_dict(from_u(best_u, lb)), lib=lib)[0]
    )
    return as_dict(from_u(best_u, lb)), m, len(cache)
