"""Tests for sns_compiler.units."""

from __future__ import annotations

import math

import pytest

from sns_compiler.units import (
    DIMENSIONLESS,
    DIMENSIONS,
    UNITS,
    Quantity,
    UnitError,
    canonical_unit,
    dim_name,
    parse_quantity,
    parse_unit,
)

D = DIMENSIONS


@pytest.mark.parametrize(
    ("unit", "factor", "dim"),
    [
        ("V", 1e3, "voltage"),
        ("mV", 1.0, "voltage"),
        ("uV", 1e-3, "voltage"),
        ("µV", 1e-3, "voltage"),
        ("μV", 1e-3, "voltage"),
        ("A", 1e9, "current"),
        ("mA", 1e6, "current"),
        ("uA", 1e3, "current"),
        ("µA", 1e3, "current"),
        ("nA", 1.0, "current"),
        ("pA", 1e-3, "current"),
        ("s", 1e3, "time"),
        ("ms", 1.0, "time"),
        ("us", 1e-3, "time"),
        ("µs", 1e-3, "time"),
        ("S", 1e6, "conductance"),
        ("mS", 1e3, "conductance"),
        ("uS", 1.0, "conductance"),
        ("µS", 1.0, "conductance"),
        ("nS", 1e-3, "conductance"),
        ("pS", 1e-6, "conductance"),
        ("F", 1e9, "capacitance"),
        ("uF", 1e3, "capacitance"),
        ("µF", 1e3, "capacitance"),
        ("nF", 1.0, "capacitance"),
        ("pF", 1e-3, "capacitance"),
        ("m", 1.0, "length"),
        ("cm", 1e-2, "length"),
        ("mm", 1e-3, "length"),
        ("um", 1e-6, "length"),
        ("µm", 1e-6, "length"),
        ("kg", 1.0, "mass"),
        ("g", 1e-3, "mass"),
        ("mg", 1e-6, "mass"),
        ("N", 1e-6, "force"),
        ("mN", 1e-9, "force"),
        ("uN", 1e-12, "force"),
        ("µN", 1e-12, "force"),
        ("rad", 1.0, "dimensionless"),
        ("deg", math.pi / 180, "dimensionless"),
        # rates are per canonical time unit, the ms: 1 Hz = 1/s = 1e-3 /ms, 1 kHz = 1e3/s = 1 /ms
        ("Hz", 1e-3, "rate"),
        ("kHz", 1.0, "rate"),
        ("%", 0.01, "dimensionless"),
    ],
)
def test_unit_table_exact(unit: str, factor: float, dim: str) -> None:
    f, d = parse_unit(unit)
    assert f == factor
    assert d == D[dim]


def test_unit_table_fully_covered() -> None:
    """Every entry of the unit table has a hand-written row above (spellings of µ aside: each of
    'u', 'µ' and 'μ' is the same entry), so that a wrong factor cannot hide in an untested unit."""
    rows = test_unit_table_exact.pytestmark[0].args[1]  # the parametrize list above
    listed = {u.replace("µ", "u").replace("μ", "u") for u, _, _ in rows}
    table = {u.replace("µ", "u").replace("μ", "u") for u in UNITS}
    assert table <= listed, f"units without a row in test_unit_table_exact: {sorted(table - listed)}"
    for u, factor, dim in rows:  # and each row checks a table entry, not a parsed compound
        assert UNITS[u] == (factor, D[dim]), u


@pytest.mark.parametrize(
    ("text", "factor", "dim"),
    [
        ("/mV", 1.0, "per_voltage"),
        ("1/mV", 1.0, "per_voltage"),
        ("1 / mV", 1.0, "per_voltage"),
        ("N/m", 1e-6, "stiffness"),
        ("N*s/m", 1e-3, "damping"),
        ("N·s/m", 1e-3, "damping"),
        ("N·m/rad", 1e-6, "torque"),
        ("N*m", 1e-6, "angular_stiffness"),
        ("mV/ms", 1.0, "voltage_rate"),
        ("m/s^2", 1e-6, "acceleration"),
        ("m/s**2", 1e-6, "acceleration"),
        ("m^2", 1.0, "area"),
        ("m/s", 1e-3, "speed"),
        ("nA/rad", 1.0, "current_per_angle"),
        ("nA/mV", 1.0, "conductance"),
        ("nA*ms/mV", 1.0, "capacitance"),
        ("kg*m/s^2", 1e-6, "force"),
        ("s^-1", 1e-3, "rate"),
    ],
)
def test_compound_units(text: str, factor: float, dim: str) -> None:
    f, d = parse_unit(text)
    assert f == pytest.approx(factor, rel=1e-12)
    assert d == D[dim]


def test_left_to_right() -> None:
    f, d = parse_unit("N/m*s")  # (N/m)*s
    assert d == D["damping"]
    assert f == pytest.approx(1e-3)
    _, d2 = parse_unit("N/m/s")  # N/(m*s)
    assert d2 == (0, 0, -3, 0, 1)


@pytest.mark.parametrize(
    ("text", "value", "dim"),
    [
        ("5 nF", 5.0, "capacitance"),
        ("-60 mV", -60.0, "voltage"),
        ("0.05 /mV", 0.05, "per_voltage"),
        ("1e-3 uS", 1e-3, "conductance"),
        ("45 N/m", 45e-6, "stiffness"),
        ("0.5", 0.5, "dimensionless"),
        ("+3 mV", 3.0, "voltage"),
        ("10 nS", 0.01, "conductance"),
        ("0.1 N*s/m", 1e-4, "damping"),
        ("5nF", 5.0, "capacitance"),
        ("  2 s ", 2000.0, "time"),
        ("1 Hz", 1e-3, "rate"),
        ("50 %", 0.5, "dimensionless"),
        (".5 mV", 0.5, "voltage"),
        (3, 3.0, "dimensionless"),
        (2.5, 2.5, "dimensionless"),
    ],
)
def test_parse_quantity(text: str | float, value: float, dim: str) -> None:
    q = parse_quantity(text)
    assert q.value == pytest.approx(value, rel=1e-12)
    assert q.dim == D[dim]


def test_parse_quantity_expected() -> None:
    assert parse_quantity("5 nF", "capacitance").value == 5.0
    assert parse_quantity("5 nF", D["capacitance"]).value == 5.0
    assert parse_quantity("2 N*m/rad", "angular_stiffness").dim == D["torque"]
    with pytest.raises(UnitError) as e:
        parse_quantity("-60 mV", "capacitance")
    assert e.value.message == "expected a capacitance such as '5 nF', found voltage '-60 mV'"
    assert e.value.offset == 4
    with pytest.raises(UnitError, match="unknown dimension 'capacitence'.*'capacitance'"):
        parse_quantity("5 nF", "capacitence")


def test_parse_quantity_errors() -> None:
    with pytest.raises(UnitError) as e:
        parse_quantity("mV")
    assert e.value.message == "a bare unit 'mV' needs a number, e.g. '1 mV'"
    assert e.value.offset == 0
    with pytest.raises(UnitError) as e:
        parse_quantity("5 mv")
    assert "did you mean 'mV'" in e.value.message
    assert e.value.offset == 2
    with pytest.raises(UnitError) as e:
        parse_quantity("5 N/mm2")
    assert e.value.offset == 4
    for bad in ["", "   ", "abc", "5 mV mV", "5 /", "1e999", "inf", "nan mV", "5 mV^99", True, None]:
        with pytest.raises(UnitError):
            parse_quantity(bad)  # type: ignore[arg-type]


def test_parse_unit_errors() -> None:
    for bad, off in [("", 0), ("   ", 3), ("mV/", 3), ("mV//ms", 3), ("foo", 0), ("mV ms", 3), ("1 mV", 2)]:
        with pytest.raises(UnitError) as e:
            parse_unit(bad)
        assert e.value.offset == off, bad


def test_dims_of_products() -> None:
    us, mv, nf = parse_quantity("1 uS"), parse_quantity("1 mV"), parse_quantity("1 nF")
    assert (us * mv).dim == D["current"]
    assert (us * mv).value == 1.0
    assert (nf / us).dim == D["time"]
    assert (nf / us).value == 1.0
    assert dim_name((nf / us).dim) == "time"
    assert dim_name((us / nf).dim) == "rate"


def test_arithmetic() -> None:
    a, b = Quantity.of(-60, "mV"), Quantity.of(10, "mV")
    assert a + b == Quantity.of(-50, "mV")
    assert a - b == Quantity.of(-70, "mV")
    assert -a == Quantity.of(60, "mV")
    assert abs(a) == Quantity.of(60, "mV")
    assert (b**2).dim == (2, 0, 0, 0, 0)
    assert (b**-1).dim == D["per_voltage"]
    assert (Quantity.of(4, "m^2") ** 0.5) == Quantity.of(2, "m")
    assert Quantity(2.0) ** 0.5 == pytest.approx(math.sqrt(2))
    assert 2 * b == Quantity.of(20, "mV")
    assert b / 2 == Quantity.of(5, "mV")
    assert (1 / b).dim == D["per_voltage"]
    assert Quantity(1.0) + 2 == Quantity(3.0)
    assert a < b and b > a and a <= a and b >= b
    assert Quantity(0.5) == 0.5
    assert hash(Quantity(0.5)) == hash(0.5)
    assert float(Quantity(0.5)) == 0.5
    with pytest.raises(UnitError, match="cannot add voltage '-60 mV' and current '1 nA'"):
        a + Quantity.of(1, "nA")
    with pytest.raises(UnitError):
        a - 1
    with pytest.raises(UnitError):
        _ = a < Quantity.of(1, "nA")
    with pytest.raises(UnitError):
        b**0.5
    with pytest.raises(UnitError):
        b ** Quantity.of(1, "mV")
    with pytest.raises(UnitError):
        Quantity(-2.0) ** 0.5
    with pytest.raises(UnitError):
        float(a)
    with pytest.raises(ZeroDivisionError):
        b / 0
    assert a != Quantity.of(-60, "nA")


def test_to_and_str() -> None:
    assert Quantity.of(10, "nS").to("nS") == pytest.approx(10)
    assert Quantity.of(1, "s").to("ms") == 1000.0
    assert Quantity.of(45, "N/m").to("N/m") == pytest.approx(45)
    with pytest.raises(UnitError, match="cannot express voltage"):
        Quantity.of(1, "mV").to("nA")
    assert str(Quantity.of(0.1, "uS")) == "0.1 µS"
    assert str(Quantity.of(-60, "mV")) == "-60 mV"
    assert str(Quantity.of(5, "nF")) == "5 nF"
    assert str(Quantity.of(0.05, "/mV")) == "0.05 /mV"
    assert str(Quantity.of(45, "N/m")) == "45 N/m"
    assert str(Quantity(0.5)) == "0.5"
    assert str(Quantity(1.0, (2, 1, -1, 0, 0))) == "1 mV^2·nA/ms"


def test_canonical_unit_and_dim_name() -> None:
    assert canonical_unit(D["voltage"]) == "mV"
    assert canonical_unit(D["current"]) == "nA"
    assert canonical_unit(D["time"]) == "ms"
    assert canonical_unit(D["conductance"]) == "µS"
    assert canonical_unit(D["capacitance"]) == "nF"
    assert canonical_unit(D["per_voltage"]) == "1/mV"
    assert canonical_unit(D["stiffness"]) == "N/m"
    assert canonical_unit(DIMENSIONLESS) == ""
    assert canonical_unit((0, 0, -2, 0, 0)) == "1/ms^2"
    assert dim_name(D["angular_stiffness"]) == "torque"
    assert dim_name(D["current_per_angle"]) == "current"
    assert dim_name((2, 1, -1, 0, 0)) == "voltage^2·current/time"
    # unnamed dimensions with only a numerator or only a denominator (base order mV, nA, ms, m, kg)
    assert dim_name((2, 0, 0, 0, 0)) == "voltage^2"
    assert dim_name((1, 1, 0, 0, 0)) == "voltage·current"
    assert dim_name((-2, 0, 0, 0, 0)) == "1/voltage^2"
    assert dim_name((0, 0, 2, 0, 0)) == "time^2"
    # Every canonical unit parses back to its own dimension.
    for dim in DIMENSIONS.values():
        unit = canonical_unit(dim)
        if unit:
            assert parse_unit(unit)[1] == dim


def test_error_show() -> None:
    with pytest.raises(UnitError) as e:
        parse_quantity("5 mv")
    assert e.value.show("5 mv").splitlines()[-1] == "    ^"


def test_power_limits_and_zero() -> None:
    mv = parse_quantity("1 mV")
    assert (mv**64).dim == (64, 0, 0, 0, 0)  # the largest exponent of a dimension allowed is 64
    with pytest.raises(UnitError, match="the power 65 of voltage is too large"):
        mv**65
    zero = parse_quantity("0 mV")
    assert zero**0 == Quantity(1.0, DIMENSIONLESS)  # x^0 = 1 for every x, 0 included
    with pytest.raises(ZeroDivisionError):
        zero**-1
    assert parse_quantity("4 mV*mV") ** 0.5 == parse_quantity("2 mV")  # a fractional power, integral dims


def test_parse_unit_needs_a_string() -> None:
    with pytest.raises(UnitError, match="a unit must be a string, got int"):
        parse_unit(5)  # type: ignore[arg-type]
