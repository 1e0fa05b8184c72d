"""Build the per-joint rig descriptions (:class:`.rig.JointSpec`) from the body and the
generated files (rest posture, the params file the mapping imports)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..body.muscles import geometry_from_points
from ..body.units import GRAVITY
from .rig import JointSpec
from .stages import Body, check_params_load, muscle_table, rest_angles


def gravity_torque(model, joint: str, q: dict[str, float]) -> float:
    """Torque (dyn·cm) of gravity on everything distal to ``joint`` about its axis, body level."""
    frames = model.link_frames(q)
    o, a = model.joint_frame(joint, q)
    F = np.array([0.0, 0.0, -GRAVITY])
    tau = 0.0
    for name in model.subtree_links(model.joint(joint).child):
        link = model.links[name]
        R, p = frames[name]
        c = p + R @ link.com
        tau += link.mass * float(a @ np.cross(c - o, F))
    return tau


def joint_specs(
    body: Body, params_out: Path, names: list[str] | None = None, pi_params: dict | None = None
) -> dict[str, JointSpec]:
    """The rig description of each joint, in body units (cm, g, s, dyn) and mV/ms.

    Each :class:`.rig.JointSpec` holds the joint's limits and rest angle (rad), the inertia of
    the segments distal to it about its axis at rest (g·cm²), both muscles' geometry and
    parameters from the params file, the passive element, the start T_max of the rule (dyn),
    the gravity torque on a grid of angles 0.3 rad beyond either limit (dyn·cm) and the physics
    and neural time steps of the mapping.

    Args:
        body: the body, from :func:`.stages.load_body`.
        params_out: the generated params file (the muscles stage must have written it).
        names: the joints to describe (default: every revolute joint of the body).
        pi_params: parameters of the PI template to pass on to the rig.

    Raises:
        SNSError: posture.yaml, passive.yaml or the params file is missing or invalid.
    """
    mp = check_params_load(body, params_out)
    q0 = rest_angles(params_out)
    model = body.model
    table = muscle_table(body, params_out)  # T_max start values by the rule, not the tuned ones
    out = {}
    for n in names or body.joints:
        J = model.joint(n)
        ms = {m.role: m for m in mp.muscles if m.joint == n}
        geo = [
            geometry_from_points(J.xyz, J.rot, J.axis, ms[r].parent_point, ms[r].child_point)
            for r in ("flexor", "extensor")
        ]
        pf = ms["flexor"].params
        qd = dict(q0)
        grid = np.linspace(J.lower - 0.3, J.upper + 0.3, 49)
        gt = []
        for qq in grid:
            qd[n] = float(qq)
            gt.append(gravity_torque(model, n, qd))
        pv = mp.passive[n]
        out[n] = JointSpec(
            name=n,
            lower=J.lower,
            upper=J.upper,
            rest=q0.get(n, 0.0),
            inertia=model.subtree_inertia_about_axis(n, q0),
            pr=np.ascontiguousarray(np.array([g[0] for g in geo])),
            cr0=np.ascontiguousarray(np.array([g[1] for g in geo])),
            axis=np.ascontiguousarray(geo[0][2]),
            L_rest=np.array([ms[r].params["rest_length"] for r in ("flexor", "extensor")]),
            l_width=np.array([ms[r].params["l_width"] for r in ("flexor", "extensor")]),
            k_se=pf["k_se"],
            k_pe=pf["k_pe"],
            b=pf["b"],
            S_m=pf["S_m"],
            x_off=pf["x_off"],
            k_pass=pv["k_pass"],
            c_pass=pv["c_pass"],
            x_rest=pv["x_rest"],
            T_max0=np.array(table[n]["T_max"], dtype=float),
            grav_q=grid,
            grav_tau=np.array(gt),
            dt_physics=mp.dt_physics_ms * 1e-3,  # s
            dt_neural=mp.dt_neural,
            pi_params=dict(pi_params or {}),
        )
    return out
