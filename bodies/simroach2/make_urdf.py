"""Generate ``simroach2.urdf`` from the geometry table below (SimRoach2, *Blaberus discoidalis*).

Run from the repository root::

    .venv/bin/python bodies/simroach2/make_urdf.py

Units of the URDF: centimetre, gram, second (see ``sns_compiler/body/units.py``); inertias in
g·cm². Every number's source (or "estimate") is in ``bodies/simroach2/README.md``.

Conventions
-----------
* Body frame: +x forward (head), +y left, +z up; origin at the thorax centre.
* Legs ``L1 L2 L3`` (left front, middle, hind) and ``R1 R2 R3``.
* Every link frame is parallel to the body frame in the zero pose, with its origin at the joint
  that moves it, so joint origins and axes are plain body-frame vectors. The zero pose is the
  rest posture (the passive springs' rest lengths are taken there).
* Joint axes (unit vectors in the body frame at the zero pose), with u the leg's horizontal
  direction and n = u × z (horizontal, perpendicular to u):
    - ThC2, CTr, FTi: about n; positive rotation raises the distal segment (levation; for FTi,
      extension) on both sides.
    - ThC1: about -z on the left, +z on the right; positive rotation is protraction (foot forward).
    - ThC3 (front) about the coxa direction, TrF (middle, hind) about the femur direction,
      times +1 on the left and -1 on the right (mirror symmetric; positive = supination, estimate).
* Proximal joints ThC2 → ThC1 (→ ThC3) share one point; the links between them are small
  (0.5 mg) "joint links" as in the paper's AnimatLab model, where each hinge needs a body.
* The tarsus is a 1 mg sphere (r = 0.05 cm) fixed at the tibia tip; its passive ball-and-socket
  is realised by a point-to-point constraint to the ground while the foot is stuck (see README).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# ---- body (rigid: head + thorax + abdomen in the base link) ------------------------------------
# name: (mass g, centre xyz cm, size xyz cm)
BODY_PARTS = {
    "head": (0.25, (1.35, 0.0, 0.0), (0.50, 0.80, 0.40)),
    "thorax": (0.85, (0.20, 0.0, 0.0), (1.80, 1.80, 0.50)),
    "abdomen": (1.20, (-1.55, 0.0, -0.02), (1.70, 1.80, 0.45)),
}

# ---- legs ---------------------------------------------------------------------------------------
# x of ThC (cm), splay angle of the leg from +x (deg), segment lengths (cm), segment masses (mg),
# segment angles below horizontal in the leg plane (deg); the tibia angle is solved so that the
# tarsus sphere touches the ground with the thorax centre at BODY_HEIGHT.
THC_Y = 0.35
THC_Z = -0.05
BODY_HEIGHT = 1.20
TARSUS_RADIUS = 0.05
TARSUS_MASS_MG = 1.0
JOINT_LINK_MASS_MG = 0.5
LEGS = {
    # pos: thc_x, splay, coxa, troch, femur, tibia, coxa_mg, troch_mg, femur_mg, tibia_mg,
    #      coxa_angle, femur_angle
    "1": dict(thc_x=0.55, splay=40.0, coxa=0.45, troch=0.0, femur=0.55, tibia=0.60,
              m_coxa=10.5, m_troch=0.0, m_femur=11.5, m_tibia=8.0, a_coxa=70.0, a_femur=10.0),
    "2": dict(thc_x=-0.15, splay=95.0, coxa=0.45, troch=0.10, femur=0.60, tibia=0.85,
              m_coxa=17.5, m_troch=2.5, m_femur=16.5, m_tibia=13.5, a_coxa=70.0, a_femur=0.0),
    "3": dict(thc_x=-0.75, splay=140.0, coxa=0.50, troch=0.10, femur=1.00, tibia=1.40,
              m_coxa=24.5, m_troch=3.5, m_femur=23.0, m_tibia=19.0, a_coxa=70.0, a_femur=-10.0),
}
SEGMENT_RADIUS = {"coxa": 0.12, "trochanter": 0.06, "femur": 0.06, "tibia": 0.04}
# Joint limits relative to the rest posture (rad), estimates.
LIMITS = {"ThC1": 1.0, "ThC2": 0.6, "ThC3": 0.8, "CTr": 0.8, "TrF": 0.5, "FTi": 1.0}
EFFORT = 1.0e4  # dyn*cm; PyBullet's effort field, unused under torque control
# PyBullet caps every joint's speed at the URDF's velocity limit: 100 rad/s was reached by the
# front FTi joints in a 10 Hz gait, so the cap is set well above any physiological speed.
VELOCITY = 1000.0  # rad/s
INERTIA_FLOOR = 2.0e-5  # g*cm^2, smallest principal inertia of any link
# The massless-in-reality linking bodies between the ThC hinges (thc_a, and thc_b in front legs)
# get an isotropic inertia of 1e-3 g*cm^2 (an armature: 3-10 % of a front leg's inertia about
# ThC1). With the 2e-5 floor the front leg's fastest joint-space mode (ThC1 and ThC3 axes only
# 20 deg apart) is ~3600 rad/s and the explicit muscle/spring coupling needs dt < 0.55 ms; with
# the armature the fastest mode drops below 2000 rad/s, so dt = 0.5 ms keeps a factor-2 margin
# (2/omega >= 2 dt, asserted by tests/body/test_modes.py). See README.md, "Time step".
JOINT_LINK_ARMATURE = 1.0e-3  # g*cm^2


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _leg_dir(u, angle_deg):
    a = math.radians(angle_deg)
    return _unit(math.cos(a) * u + np.array([0.0, 0.0, -math.sin(a)]))


def _rod_inertia(mass, length, radius, direction):
    """Inertia tensor (g*cm^2, body frame) of a solid cylinder along ``direction`` about its COM."""
    i_perp = mass * (3 * radius**2 + length**2) / 12.0
    i_ax = mass * radius**2 / 2.0
    d = _unit(direction)
    tensor = i_perp * np.eye(3) + (i_ax - i_perp) * np.outer(d, d)
    return _floor(tensor)


def _floor(tensor):
    w, v = np.linalg.eigh(tensor)
    w = np.maximum(w, INERTIA_FLOOR)
    return (v * w) @ v.T


def _box_inertia(mass, size):
    x, y, z = size
    return np.diag([mass * (y * y + z * z), mass * (x * x + z * z), mass * (x * x + y * y)]) / 12.0


def _fmt(x):
    return f"{x:.10g}"


def _vec(v):
    return " ".join(_fmt(float(c)) for c in v)


def _inertial(mass, com, tensor):
    t = tensor
    return (
        f'    <inertial>\n      <origin xyz="{_vec(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_fmt(mass)}"/>\n'
        f'      <inertia ixx="{_fmt(t[0, 0])}" ixy="{_fmt(t[0, 1])}" ixz="{_fmt(t[0, 2])}" '
        f'iyy="{_fmt(t[1, 1])}" iyz="{_fmt(t[1, 2])}" izz="{_fmt(t[2, 2])}"/>\n    </inertial>\n'
    )


def _capsule_visual(start, end, radius, colour):
    """A cylinder visual from ``start`` to ``end`` (link frame)."""
    d = np.asarray(end) - np.asarray(start)
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return ""
    d = d / length
    mid = (np.asarray(start) + np.asarray(end)) / 2.0
    # rpy that turns +z into d (roll about x, then pitch about y; yaw 0 is enough for a cylinder)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0])
    return (
        f'    <visual>\n      <origin xyz="{_vec(mid)}" rpy="0 {_fmt(pitch)} {_fmt(yaw)}"/>\n'
        f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>\n'
        f'      <material name="{colour}"/>\n    </visual>\n'
    )


def build():
    """Return (urdf_text, summary dict)."""
    out = ['<?xml version="1.0"?>\n',
           "<!-- GENERATED by bodies/simroach2/make_urdf.py; do not edit by hand. -->\n",
           "<!-- Units: cm, g, s (inertia g*cm^2, effort dyn*cm). -->\n",
           '<robot name="simroach2">\n',
           '  <material name="body"><color rgba="0.45 0.25 0.1 1"/></material>\n',
           '  <material name="leg"><color rgba="0.6 0.35 0.15 1"/></material>\n',
           '  <material name="tarsus"><color rgba="0.1 0.1 0.1 1"/></material>\n']
    # base link
    masses = [p[0] for p in BODY_PARTS.values()]
    centres = np.array([p[1] for p in BODY_PARTS.values()])
    m_body = float(sum(masses))
    com = (centres * np.array(masses)[:, None]).sum(0) / m_body
    tensor = np.zeros((3, 3))
    for (m, c, size) in BODY_PARTS.values():
        r = np.asarray(c) - com
        tensor += _box_inertia(m, size) + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    out.append('  <link name="thorax">\n')
    out.append(_inertial(m_body, com, tensor))
    for name, (_m, c, size) in BODY_PARTS.items():
        out.append(
            f'    <visual name="{name}">\n      <origin xyz="{_vec(c)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{_vec(size)}"/></geometry>\n'
            f'      <material name="body"/>\n    </visual>\n'
            f'    <collision name="{name}">\n      <origin xyz="{_vec(c)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{_vec(size)}"/></geometry>\n    </collision>\n'
        )
    out.append("  </link>\n")

    summary = {"body_mass_g": m_body, "legs": {}}
    total = m_body
    for side, s in (("L", 1.0), ("R", -1.0)):
        for pos, g in LEGS.items():
            leg = side + pos
            text, info = _leg(leg, s, pos, g)
            out.append(text)
            summary["legs"][leg] = info
            total += info["mass_g"]
    out.append("</robot>\n")
    summary["total_mass_g"] = total
    return "".join(out), summary


def _joint(name, jtype, parent, child, origin, axis=None, limit=None):
    text = (f'  <joint name="{name}" type="{jtype}">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="{_vec(origin)}" rpy="0 0 0"/>\n')
    if axis is not None:
        text += f'    <axis xyz="{" ".join(repr(float(c)) for c in _unit(axis))}"/>\n'
    if limit is not None:
        text += (f'    <limit lower="{_fmt(-limit)}" upper="{_fmt(limit)}" '
                 f'effort="{_fmt(EFFORT)}" velocity="{_fmt(VELOCITY)}"/>\n'
                 '    <dynamics damping="0" friction="0"/>\n')
    return text + "  </joint>\n"


def _link(name, mass_g, com, tensor, visual=""):
    return f'  <link name="{name}">\n' + _inertial(mass_g, com, tensor) + visual + "  </link>\n"


def _leg(leg, s, pos, g):
    front = pos == "1"
    psi = math.radians(g["splay"])
    u = np.array([math.cos(psi), s * math.sin(psi), 0.0])
    n = _unit(np.cross(u, [0.0, 0.0, 1.0]))
    d_coxa = _leg_dir(u, g["a_coxa"])
    d_fem = _leg_dir(u, g["a_femur"])
    thc = np.array([g["thc_x"], s * THC_Y, THC_Z])
    depth_coxa_fem = -(g["coxa"] * d_coxa[2] + (g["troch"] + g["femur"]) * d_fem[2])
    need = BODY_HEIGHT - TARSUS_RADIUS + THC_Z - depth_coxa_fem
    if not 0.0 < need < g["tibia"]:
        raise SystemExit(f"leg {leg}: tibia cannot reach the ground ({need:.3f} cm needed)")
    a_tib = math.degrees(math.asin(need / g["tibia"]))
    d_tib = _leg_dir(u, a_tib)
    jl = JOINT_LINK_MASS_MG * 1e-3
    eye = JOINT_LINK_ARMATURE * np.eye(3)
    mm = 1e-3
    text = []
    info = {"tibia_angle_deg": a_tib, "mass_g": 0.0}

    def add_mass(m):
        info["mass_g"] += m

    # ThC2 (about n) -> joint link a
    text.append(_joint(f"{leg}_ThC2", "revolute", "thorax", f"{leg}_thc_a", thc, n,
                       LIMITS["ThC2"]))
    text.append(_link(f"{leg}_thc_a", jl, [0, 0, 0], eye))
    add_mass(jl)
    parent = f"{leg}_thc_a"
    thc1_axis = np.array([0.0, 0.0, -s])
    if front:
        text.append(_joint(f"{leg}_ThC1", "revolute", parent, f"{leg}_thc_b", [0, 0, 0],
                           thc1_axis, LIMITS["ThC1"]))
        text.append(_link(f"{leg}_thc_b", jl, [0, 0, 0], eye))
        add_mass(jl)
        text.append(_joint(f"{leg}_ThC3", "revolute", f"{leg}_thc_b", f"{leg}_coxa", [0, 0, 0],
                           s * d_coxa, LIMITS["ThC3"]))
    else:
        text.append(_joint(f"{leg}_ThC1", "revolute", parent, f"{leg}_coxa", [0, 0, 0],
                           thc1_axis, LIMITS["ThC1"]))
    m_cx = (g["m_coxa"] - JOINT_LINK_MASS_MG * (2 if front else 1)) * mm
    end_cx = g["coxa"] * d_coxa
    text.append(_link(f"{leg}_coxa", m_cx, end_cx / 2,
                      _rod_inertia(m_cx, g["coxa"], SEGMENT_RADIUS["coxa"], d_coxa),
                      _capsule_visual([0, 0, 0], end_cx, SEGMENT_RADIUS["coxa"], "leg")))
    add_mass(m_cx)
    if front:
        femur_parent_joint = f"{leg}_CTr"
        text.append(_joint(femur_parent_joint, "revolute", f"{leg}_coxa", f"{leg}_femur",
                           end_cx, n, LIMITS["CTr"]))
    else:
        text.append(_joint(f"{leg}_CTr", "revolute", f"{leg}_coxa", f"{leg}_trochanter", end_cx,
                           n, LIMITS["CTr"]))
        m_tr = g["m_troch"] * mm
        end_tr = g["troch"] * d_fem
        text.append(_link(f"{leg}_trochanter", m_tr, end_tr / 2,
                          _rod_inertia(m_tr, g["troch"], SEGMENT_RADIUS["trochanter"], d_fem),
                          _capsule_visual([0, 0, 0], end_tr, SEGMENT_RADIUS["trochanter"],
                                          "leg")))
        add_mass(m_tr)
        text.append(_joint(f"{leg}_TrF", "revolute", f"{leg}_trochanter", f"{leg}_femur", end_tr,
                           s * d_fem, LIMITS["TrF"]))
    m_fe = g["m_femur"] * mm
    end_fe = g["femur"] * d_fem
    text.append(_link(f"{leg}_femur", m_fe, end_fe / 2,
                      _rod_inertia(m_fe, g["femur"], SEGMENT_RADIUS["femur"], d_fem),
                      _capsule_visual([0, 0, 0], end_fe, SEGMENT_RADIUS["femur"], "leg")))
    add_mass(m_fe)
    text.append(_joint(f"{leg}_FTi", "revolute", f"{leg}_femur", f"{leg}_tibia", end_fe, n,
                       LIMITS["FTi"]))
    m_ti = (g["m_tibia"] - TARSUS_MASS_MG) * mm
    end_ti = g["tibia"] * d_tib
    text.append(_link(f"{leg}_tibia", m_ti, end_ti / 2,
                      _rod_inertia(m_ti, g["tibia"], SEGMENT_RADIUS["tibia"], d_tib),
                      _capsule_visual([0, 0, 0], end_ti, SEGMENT_RADIUS["tibia"], "leg")))
    add_mass(m_ti)
    # tarsus: a sphere whose centre is the tibia tip
    text.append(_joint(f"{leg}_tarsus_fixed", "fixed", f"{leg}_tibia", f"{leg}_tarsus", end_ti))
    m_ta = TARSUS_MASS_MG * mm
    sph = (f'    <visual>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
           f'      <geometry><sphere radius="{_fmt(TARSUS_RADIUS)}"/></geometry>\n'
           f'      <material name="tarsus"/>\n    </visual>\n'
           f'    <collision>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
           f'      <geometry><sphere radius="{_fmt(TARSUS_RADIUS)}"/></geometry>\n'
           f'    </collision>\n')
    i_sph = _floor(0.4 * m_ta * TARSUS_RADIUS**2 * np.eye(3))
    text.append(_link(f"{leg}_tarsus", m_ta, [0, 0, 0], i_sph, sph))
    add_mass(m_ta)
    return "".join(text), info


def main(argv=None):
    text, summary = build()
    out = HERE / "simroach2.urdf"
    out.write_text(text, encoding="utf-8")
    print(f"wrote {out} (total mass {summary['total_mass_g']:.4f} g, "
          f"body {summary['body_mass_g']:.3f} g)")
    for leg, info in summary["legs"].items():
        print(f"  {leg}: mass {info['mass_g'] * 1e3:.1f} mg, "
              f"tibia {info['tibia_angle_deg']:.1f} deg below horizontal")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
