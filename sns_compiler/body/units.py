"""The scaled unit system of bodies in PyBullet, and conversions to it.

PyBullet misbehaves at insect scale in SI units (several contact points per foot, sinking feet,
5-9x slower steps, measured when the body was built; docs/closed-loop.md), so bodies are simulated in
**centimetre-gram-second (CGS)** units:

| quantity  | body unit     | in SI      |
|-----------|---------------|------------|
| length    | cm            | 1e-2 m     |
| mass      | g             | 1e-3 kg    |
| time      | s             | 1 s        |
| force     | dyn = g·cm/s² | 1e-5 N     |
| torque    | dyn·cm        | 1e-7 N·m   |
| stiffness | dyn/cm        | 1e-3 N/m   |
| damping   | dyn·s/cm      | 1e-3 N·s/m |
| inertia   | g·cm²         | 1e-7 kg·m² |
| gravity   | 981 cm/s²     | 9.81 m/s²  |

URDF files of bodies are written in these units (lengths in cm, masses in g, inertias in g·cm²).
The muscle equations run in the same units, so that no conversion happens in the hot loop.

Files (mapping, generated parameters) give quantities as strings with units; they are parsed by
:func:`sns_compiler.units.parse_quantity` into the project's canonical units (mV, nA, ms, m, kg)
and converted here with :func:`canonical_to_body`. Neural quantities stay in mV, nA and ms.
"""

from __future__ import annotations

# One body unit expressed in SI.
LENGTH_SI = 1e-2  # m per cm
"""One cm in m."""
MASS_SI = 1e-3  # kg per g
"""One g in kg."""
TIME_SI = 1.0  # s per s
"""One body time unit (s) in s."""
FORCE_SI = MASS_SI * LENGTH_SI / TIME_SI**2  # N per dyn = 1e-5
"""One dyn in N (1e-5)."""
TORQUE_SI = FORCE_SI * LENGTH_SI  # N·m per dyn·cm = 1e-7
"""One dyn·cm in N·m (1e-7)."""
GRAVITY = 9.81 / LENGTH_SI  # cm/s²
"""Standard gravity in body units: 981 cm/s²."""

# Canonical (sns_compiler.units) base units expressed in SI: m, kg, ms.
_CANON_L = 1.0
_CANON_M = 1.0
_CANON_T = 1e-3

#: Body unit per dimension name of ``sns_compiler.units`` (as SI factor of one body unit).
_BODY_SI: dict[str, float] = {
    "length": LENGTH_SI,
    "mass": MASS_SI,
    "time": TIME_SI,
    "speed": LENGTH_SI / TIME_SI,
    "acceleration": LENGTH_SI / TIME_SI**2,
    "force": FORCE_SI,
    "stiffness": FORCE_SI / LENGTH_SI,
    "damping": FORCE_SI * TIME_SI / LENGTH_SI,
    "torque": TORQUE_SI,
    "angular_stiffness": TORQUE_SI,
    "angular_damping": TORQUE_SI * TIME_SI,
    "inertia": MASS_SI * LENGTH_SI**2,
    "angle": 1.0,
    "dimensionless": 1.0,
    "angular_velocity": 1.0 / TIME_SI,
    "rate": 1.0 / TIME_SI,
}

#: SI value of one canonical unit of each dimension (canonical uses ms instead of s).
_CANON_SI: dict[str, float] = {
    "length": _CANON_L,
    "mass": _CANON_M,
    "time": _CANON_T,
    "speed": _CANON_L / _CANON_T,
    "acceleration": _CANON_L / _CANON_T**2,
    "force": _CANON_M * _CANON_L / _CANON_T**2,
    "stiffness": _CANON_M / _CANON_T**2,
    "damping": _CANON_M / _CANON_T,
    "torque": _CANON_M * _CANON_L**2 / _CANON_T**2,
    "angular_stiffness": _CANON_M * _CANON_L**2 / _CANON_T**2,
    "angular_damping": _CANON_M * _CANON_L**2 / _CANON_T,
    "inertia": _CANON_M * _CANON_L**2,
    "angle": 1.0,
    "dimensionless": 1.0,
    "angular_velocity": 1.0 / _CANON_T,
    "rate": 1.0 / _CANON_T,
}

#: Display names of body units.
BODY_UNIT_NAME: dict[str, str] = {
    "length": "cm",
    "mass": "g",
    "time": "s",
    "force": "dyn",
    "stiffness": "dyn/cm",
    "damping": "dyn*s/cm",
    "torque": "dyn*cm",
    "inertia": "g*cm^2",
}
"""Display name of the body unit of each dimension name (``sns_compiler.units``) that has one."""


def canonical_to_body(value: float, dim_name: str) -> float:
    """Convert a value in sns_compiler canonical units (m, kg, ms) into body (CGS) units."""
    return value * _CANON_SI[dim_name] / _BODY_SI[dim_name]


def si_to_body(value: float, dim_name: str) -> float:
    """Convert an SI value into body (CGS) units."""
    return value / _BODY_SI[dim_name]


def body_to_si(value: float, dim_name: str) -> float:
    """Convert a body-unit (CGS) value into SI."""
    return value * _BODY_SI[dim_name]
