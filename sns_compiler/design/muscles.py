"""Muscle parameters (paper §2.5.3-2.5.4) and attachment geometry.

* Attachment points (the body author's first-estimate rule, reused so that the body keeps its
  validated geometry): on the parent, 0.3 cm from the joint,
  perpendicular to the child segment in the plane of motion (extensor on the side it pulls
  towards, flexor opposite); on the child, 0.06 cm from the joint along the child segment.
* Rest lengths: the muscle lengths at the rest posture (``rest_length``); the passive element
  shares the flexor's attachment points and its x_rest is the flexor's rest length.
* k_se = 45 N/m, k_pe = 11.24 N/m (Blümel et al. 2012, paper ref. 50, Fig. 3), b = 0.1 N·s/m.
* l_width = 0.33·L_rest: A = (1 − Δx²/l_width²)·T_ce is zero at Δx = ±0.33·L_rest, i.e. at 67 %
  and 133 % of the rest length (paper §2.5.4, ref. 54).
* Stimulus-tension curve: S_m = 0.4 /mV and x_off = −50 mV. The paper fits these to insect
  slow-muscle data (refs. 51-53: Guschlbauer et al. 2007 J Exp Biol 210:1092, Blümel et al.
  2012 Biol Cybern 106:559, Hooper et al. 2016): tension rises sigmoidally over the graded
  motor neuron's depolarisation and saturates. Those data are not available here, so the curve
  is placed on the motor neuron's 20 mV window (−60..−40 mV) with its midpoint at −50 mV and
  1.8 % / 98.2 % of T_max at the ends (docs/equations.md §5.2 design note).
* y_off = −T_max/(1 + exp(S_m·(x_off − V_rest))): a motor neuron at rest (−60 mV) gives 0 N.
"""

from __future__ import annotations

import math

import numpy as np

from ..body.muscles import geometry_from_points, muscle_lengths
from ..body.urdf_model import URDFModel

PARENT_ARM = 0.30  # cm
CHILD_ARM = 0.06  # cm
K_SE = 45.0  # N/m
K_PE = 11.24  # N/m
B = 0.1  # N·s/m
S_M = 0.4  # 1/mV
X_OFF = -50.0  # mV
V_REST = -60.0  # mV
WIDTH = 0.33  # of L_rest


def l_width_for(rest_length: float, frac: float = WIDTH) -> float:
    """Width l_width of the length-tension curve: ``frac`` of the rest length, in its unit (cm)."""
    return frac * rest_length


def active_length_factor(length: float, rest_length: float, l_width: float) -> float:
    """Eq. (2): the fraction 1 − Δx²/l_width² of T_ce the muscle develops at ``length``.

    Δx = length − rest_length; the factor is 1 at rest length and clipped at 0 beyond
    ±l_width. All three lengths in one unit (cm in the body).
    """
    dx = length - rest_length
    return max(0.0, 1.0 - dx * dx / (l_width * l_width))


def y_off_for(T_max: float, S_m: float = S_M, x_off: float = X_OFF, V_rest: float = V_REST) -> float:
    """The offset y_off of eq. (3) that makes the tension zero at the motor neuron's rest.

    Args:
        T_max: maximum tension (any force unit; the result is in the same unit).
        S_m: steepness of the stimulus-tension sigmoid (1/mV).
        x_off: its midpoint (mV).
        V_rest: the motor neuron's rest potential (mV), where T_ce = 0.

    Returns:
        −T_max/(1 + exp(S_m·(x_off − V_rest))), negative.
    """
    return -T_max / (1.0 + math.exp(S_m * (x_off - V_rest)))


def t_ce(V: float, T_max: float, S_m: float, x_off: float, y_off: float) -> float:
    """Eq. (3), clipped at >= 0 (as the body's kernel): the active tension at motor-neuron
    potential ``V`` (mV), T_max/(1 + exp(S_m·(x_off − V))) + y_off, in the unit of ``T_max`` and
    ``y_off``; ``S_m`` in 1/mV, ``x_off`` in mV."""
    return max(0.0, T_max / (1.0 + math.exp(S_m * (x_off - V))) + y_off)


def _unit(v):
    return v / np.linalg.norm(v)


def attachment_points(model: URDFModel, joint_name: str):
    """(flexor, extensor) as (parent_point, child_point) in link frames (cm)."""
    j = model.joint(joint_name)
    frames = model.link_frames()
    Rp, pp = frames[j.parent]
    Rc, pc = frames[j.child]
    o = pc
    a = Rc @ j.axis
    e = None
    link = j.child
    while e is None:
        nxt = [k for k in model.joints.values() if k.parent == link]
        if not nxt:
            break
        d = frames[nxt[0].child][1] - o
        if np.linalg.norm(d) > 1e-9:
            e = d
        link = nxt[0].child
    if e is None:
        e = np.array([0.0, 0.0, -1.0])
    e = e - np.dot(e, a) * a
    if np.linalg.norm(e) < 1e-6:
        z = np.array([0.0, 0.0, 1.0])
        e = z - np.dot(z, a) * a
        if np.linalg.norm(e) < 1e-6:
            e = np.array([1.0, 0.0, 0.0]) - a[0] * a
    e = _unit(e)
    m = np.cross(a, e)
    child_world = o + CHILD_ARM * e
    out = []
    for sign in (-1.0, 1.0):  # flexor, extensor
        parent_world = o + sign * PARENT_ARM * m
        out.append((Rp.T @ (parent_world - pp), Rc.T @ (child_world - pc)))
    return out


def length_and_arm(model: URDFModel, joint_name: str, parent_point, child_point, q: float):
    """(L, dL/dq) of a muscle at joint angle q (cm, cm/rad) with the body's kernel."""
    j = model.joint(joint_name)
    pr, cr0, ax = geometry_from_points(j.xyz, j.rot, j.axis, parent_point, child_point)
    L = np.zeros(1)
    s = np.zeros(1)
    muscle_lengths(np.array([float(q)]), np.zeros(1, dtype=np.int64), pr[None], cr0[None], ax[None], L, s)
    return float(L[0]), float(s[0])
