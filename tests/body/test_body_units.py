"""The CGS unit system of bodies (sns_compiler/body/units.py), checked against hand-derived values.

Every expected number below is derived by hand from the definitions cm = 1e-2 m, g = 1e-3 kg,
dyn = g·cm/s² and the project's canonical units (m, kg, ms; sns_compiler/units.py), never from the
module's own factors.
"""

from __future__ import annotations

import pytest

from sns_compiler.body import units as bu


def test_gravity_is_standard_gravity_in_cm_per_s2() -> None:
    # standard gravity g0 = 9.80665 m/s² (CGPM 1901); the project uses 9.81 m/s², i.e.
    # 9.81 m/s² · 100 cm/m = 981 cm/s²
    assert bu.GRAVITY == pytest.approx(981.0, rel=1e-12)
    assert bu.GRAVITY == pytest.approx(980.665, rel=1e-3)  # within 0.1 % of g0
    assert bu.body_to_si(bu.GRAVITY, "acceleration") == pytest.approx(9.81, rel=1e-12)
    # a 1 g mass weighs 981 dyn = 981e-5 N = 9.81 mN
    assert bu.body_to_si(1.0 * bu.GRAVITY, "force") == pytest.approx(9.81e-3, rel=1e-12)


@pytest.mark.parametrize(
    ("value", "dim", "body"),
    [
        (1.0, "length", 100.0),  # 1 m = 100 cm
        (1.0, "mass", 1000.0),  # 1 kg = 1000 g
        (1.0, "force", 1e5),  # 1 N = 1 kg·m/s² = 1e3 g · 1e2 cm/s² = 1e5 dyn
        (1.0, "torque", 1e7),  # 1 N·m = 1e5 dyn · 1e2 cm
        (1.0, "stiffness", 1e3),  # 1 N/m = 1e5 dyn / 1e2 cm
        (1.0, "damping", 1e3),  # 1 N·s/m = 1e5 dyn·s / 1e2 cm
        (1.0, "inertia", 1e7),  # 1 kg·m² = 1e3 g · 1e4 cm²
        (1.0, "acceleration", 100.0),  # 1 m/s² = 100 cm/s²
    ],
)
def test_si_to_body(value: float, dim: str, body: float) -> None:
    assert bu.si_to_body(value, dim) == pytest.approx(body, rel=1e-12)
    assert bu.body_to_si(body, dim) == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize(
    ("value", "dim", "body"),
    [
        (1.0, "time", 1e-3),  # 1 ms = 1e-3 s
        (1.0, "rate", 1e3),  # 1 /ms = 1e3 /s
        (1.0, "length", 100.0),  # canonical length is the metre
        (1.0, "mass", 1000.0),  # canonical mass is the kilogram
        # canonical force kg·m/ms² = 1e6 N = 1e11 dyn
        (1.0, "force", 1e11),
        # canonical acceleration m/ms² = 1e6 m/s² = 1e8 cm/s²
        (1.0, "acceleration", 1e8),
        # canonical stiffness kg/ms² = 1e6 N/m = 1e9 dyn/cm
        (1.0, "stiffness", 1e9),
        # canonical damping kg/ms = 1e3 N·s/m = 1e6 dyn·s/cm
        (1.0, "damping", 1e6),
        # canonical torque kg·m²/ms² = 1e6 N·m = 1e13 dyn·cm
        (1.0, "torque", 1e13),
    ],
)
def test_canonical_to_body(value: float, dim: str, body: float) -> None:
    assert bu.canonical_to_body(value, dim) == pytest.approx(body, rel=1e-12)
