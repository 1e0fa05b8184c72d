"""Passive joint stiffness and damping (paper §2.5.2).

* Torque: each leg carries weight/6 (split equally). The joint torques that hold it are
  τ = Jᵀ·F with J the manipulator (linear) Jacobian of the tarsus in the body frame at the rest
  posture and F = (0, 0, W/6) the ground's push on the foot.
* Stiffness: the spring must produce |τ| at a deflection of 0.1 rad: k_j = |τ|/0.1 rad. A joint
  whose axis is (nearly) vertical carries no weight torque (ThC1, the yaw joint) and would get
  k_j ≈ 0, i.e. no restoring force at all; such joints get a floor of ``floor`` (20 %) of the
  leg's largest k_j (the body author's rule; stated in docs/design.md).
* Damping: the distal segments are held rigid; I_eff is their inertia about the joint axis at
  the rest posture. The joint is a damped oscillator I·θ̈ + c·θ̇ + k·θ = 0 with damping ratio
  ζ = c/(2·√(k·I)); c_j = 2·ζ·√(k_j·I_eff) with ζ = 2 (> 1: overdamped, as insect joints are;
  paper ref. 35).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..body.units import GRAVITY
from ..body.urdf_model import URDFModel

DEFLECTION = 0.1  # rad
ZETA = 2.0
FLOOR = 0.2


@dataclass
class JointPassive:
    """The passive parameters of one joint in body units: the weight torque it holds at rest
    ``tau`` (dyn·cm), stiffness ``k`` (dyn·cm/rad), damping ``c`` (dyn·cm·s/rad), the inertia
    ``inertia`` of the segments distal to it about its axis (g·cm²), and ``floored``: whether ``k``
    was raised to the floor of the leg's largest stiffness."""

    joint: str
    tau: float  # dyn·cm, weight torque
    k: float  # dyn·cm/rad
    c: float  # dyn·cm·s/rad
    inertia: float  # g·cm²
    floored: bool

    @property
    def zeta(self) -> float:
        """The damping ratio c/(2·√(k·I)) these values give (dimensionless)."""
        return damping_ratio(self.k, self.c, self.inertia)


def damping_ratio(k: float, c: float, inertia: float) -> float:
    """ζ = c/(2·√(k·I)) of the oscillator I·θ̈ + c·θ̇ + k·θ = 0 (dimensionless; k, c and I in one
    consistent unit system, e.g. dyn·cm/rad, dyn·cm·s/rad and g·cm²).

    Raises ZeroDivisionError if k·I is 0 and ValueError (math domain) if it is negative.
    """
    return c / (2.0 * math.sqrt(k * inertia))


def stiffness_for(tau: float, deflection: float = DEFLECTION) -> float:
    """The stiffness whose spring holds ``|tau|`` at ``deflection`` (rad): |τ|/deflection, in the
    unit of ``tau`` per rad."""
    return abs(tau) / deflection


def damping_for(k: float, inertia: float, zeta: float = ZETA) -> float:
    """The damping 2·ζ·√(k·I) that gives the damping ratio ``zeta`` with stiffness ``k`` and
    inertia ``inertia`` (consistent units, as :func:`damping_ratio`)."""
    return 2.0 * zeta * math.sqrt(k * inertia)


def leg_passive(
    model: URDFModel,
    foot: str,
    q: dict[str, float],
    load: float,
    zeta: float = ZETA,
    floor: float = FLOOR,
    deflection: float = DEFLECTION,
) -> list[JointPassive]:
    """Passive parameters of the joints of the chain to ``foot`` carrying ``load`` (dyn).

    ``q`` are the rest angles (rad); ``zeta`` the damping ratio, ``floor`` the fraction of the
    leg's largest stiffness no joint goes below, ``deflection`` the angle (rad) at which the
    spring holds the weight torque. Units of the results: see :class:`JointPassive`.
    """
    names, J = model.jacobian(foot, (0.0, 0.0, 0.0), q)
    tau = J.T @ np.array([0.0, 0.0, load])
    ks = np.array([stiffness_for(t, deflection) for t in tau])
    kmin = floor * float(ks.max())
    out = []
    for n, t, kv in zip(names, tau, ks, strict=True):
        k = max(float(kv), kmin)
        inertia = model.subtree_inertia_about_axis(n, q)
        out.append(JointPassive(n, float(t), k, damping_for(k, inertia, zeta), inertia, kv < kmin))
    return out


def body_passive(model: URDFModel, feet: dict[str, str], q: dict[str, float], **kw) -> list[JointPassive]:
    """All legs; the weight W = m_total·g is split equally over the legs."""
    load = model.total_mass * GRAVITY / len(feet)
    out = []
    for foot in feet.values():
        out += leg_passive(model, foot, q, load, **kw)
    return out
