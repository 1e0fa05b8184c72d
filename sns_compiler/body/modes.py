"""The body's fastest joint-space mode, and the physics step it allows.

The muscles and passive springs are coupled to PyBullet explicitly: their torques are computed
from the joint angles at the start of a step and held over it. For a linear system
M·q̈ = −K·q stepped that way (semi-implicit Euler, as PyBullet integrates), a mode of angular
frequency ω is stable only while ω·dt < 2. The stiffest modes are those of the lightest links,
so the bound is set by the largest ω of the generalised eigenproblem K·v = ω²·M·v, with

* M the joint block of the mass matrix at the rest pose, thorax held (the legs' own inertia);
* K diagonal, per joint: the passive spring k_pass·(dL/dq)² plus each muscle's series spring
  k_se·(dL/dq)². At the time scale of one step a muscle is as stiff as its series element (the
  damper b of eq. 1 passes a fast length change straight to it), so k_se, not the static
  k_se·k_pe/(k_se + k_pe), is the stiffness that matters for stability.

:func:`fastest_mode` returns ω_max and the joints that move most in that mode;
``2/ω_max ≥ 2·dt`` is the margin the default step keeps (tests/body/test_modes.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Mode:
    """One joint-space mode: its angular frequency ``omega`` (rad/s) and the joints that carry the
    largest shares of its kinetic energy (``shares``, fractions summing to at most 1)."""

    omega: float  # rad/s
    joints: list[str]  # the joints with the largest share of the mode, largest first
    shares: list[float]  # their share of the mode's kinetic energy

    @property
    def dt_limit(self) -> float:
        """Largest stable explicit step 2/ω (s)."""
        return 2.0 / self.omega


def stiffness_matrix(mapping, q: np.ndarray) -> np.ndarray:
    """Diagonal joint stiffness (dyn·cm/rad) at joint angles ``q``: passive springs plus the
    muscles' series springs, each times (dL/dq)²."""
    from .muscles import muscle_lengths

    muscles, passive = mapping.muscle_set(), mapping.passive_set()
    n = len(mapping.joints)
    K = np.zeros(n)
    L = np.zeros(len(muscles))
    s = np.zeros(len(muscles))
    muscle_lengths(q, muscles.joint, muscles.pr, muscles.cr0, muscles.axis, L, s)
    np.add.at(K, muscles.joint, muscles.k_se * s * s)
    Lp = np.zeros(len(passive.joint))
    sp = np.zeros(len(passive.joint))
    muscle_lengths(q, passive.joint, passive.pr, passive.cr0, passive.axis, Lp, sp)
    np.add.at(K, passive.joint, passive.k_pass * sp * sp)
    return np.diag(K)


def fastest_mode(mapping, q: np.ndarray | None = None, top: int = 3) -> Mode:
    """The fastest joint-space mode of the body of ``mapping`` at joint angles ``q`` (default:
    the rest pose, all zeros), with the thorax held."""
    from scipy.linalg import eigh

    body = mapping.build_body(fixed_base=True, base_height=3.0)
    try:
        w = body.world
        q = np.zeros(w.n) if q is None else np.asarray(q, dtype=float)
        w.set_joint_positions(q)
        M = w.mass_matrix()
    finally:
        body.world.close()
    K = stiffness_matrix(mapping, q)
    lam, vec = eigh(K, M)
    k = int(np.argmax(lam))
    v = vec[:, k]
    energy = v * (M @ v)
    share = np.abs(energy) / np.abs(energy).sum()
    order = np.argsort(-share)[:top]
    return Mode(float(np.sqrt(lam[k])), [mapping.joints[i] for i in order], [float(share[i]) for i in order])
