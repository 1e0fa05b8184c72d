"""Tests for sns_compiler.expr."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sns_compiler.expr import ExprError, evaluate, names_in
from sns_compiler.units import DIMENSIONS, Quantity, UnitError

D = DIMENSIONS


def q(value: float, unit: str = "") -> Quantity:
    return Quantity.of(value, unit)


def transmission(k: Quantity, R: Quantity) -> Quantity:
    """Toy design rule: needs a dimensionless k and a voltage R."""
    R.require("voltage")
    return k * R / q(1, "mV") * q(1, "uS")


FUNCS = {"transmission": transmission}
NAMES = {"g": q(0.5, "uS"), "E": q(-60, "mV"), "k": 2, "mass": q(3, "kg"), "C": q(5, "nF")}


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("3", q(3)),
        ("0.5", q(0.5)),
        ("1e-3", q(1e-3)),
        (".5", q(0.5)),
        ("5 nF", q(5, "nF")),
        ("5nF", q(5, "nF")),
        ("0.05/mV", q(0.05, "/mV")),
        ("0.05 /mV", q(0.05, "/mV")),
        ("-60 mV", q(-60, "mV")),
        ("45 N/m", q(45, "N/m")),
        ("2 N*s/m", q(2, "N*s/m")),
        ("2 mV * 3", q(6, "mV")),
        ("10 nA / 2", q(5, "nA")),
        ("10 nA/2", q(5, "nA")),
        ("1/ms", q(1, "1/ms")),
        ("2*mV", q(2, "mV")),
        ("2 m^2", q(2, "m^2")),
        ("1 + 2 * 3", q(7)),
        ("(1 + 2) * 3", q(9)),
        ("2 ** 3", q(8)),
        ("2 ^ 3 ^ 2", q(512)),
        ("-2 ** 2", q(-4)),
        ("2 ** -1", q(0.5)),
        ("+-+3", q(-3)),
        ("8 / 2 / 2", q(2)),
        ("7 - 2 - 1", q(4)),
        ("(2 mV)^2 / (1 mV)", q(4, "mV")),
        ("g * 2", q(1, "uS")),
        ("E - 10 mV", q(-70, "mV")),
        ("k * E", q(-120, "mV")),
        ("mass * 2", q(6, "kg")),
        ("C / g", q(10, "ms")),
        ("1 uS * 1 mV", q(1, "nA")),
        ("5 nF / 1 uS", q(5, "ms")),
        ("exp(0)", q(1)),
        ("log(exp(2))", q(2)),
        ("sqrt(4 m^2)", q(2, "m")),
        ("sqrt(9)", q(3)),
        ("min(1 mV, -2 mV, 3 mV)", q(-2, "mV")),
        ("max(1 mV, 2 mV)", q(2, "mV")),
        ("abs(-3 nA)", q(3, "nA")),
        ("pi", q(math.pi)),
        ("2 * pi * 1 Hz", q(2 * math.pi * 1e-3, "/ms")),
        ("90 deg", q(math.pi / 2)),
        ("50 %", q(0.5)),
        ("transmission(k=1, R=20 mV)", q(20, "uS")),
        ("transmission(2, 10 mV)", q(20, "uS")),
        ("transmission(k, R=E)", q(-120, "uS")),
        ("max(transmission(k=1, R=20 mV), 1 uS)", q(20, "uS")),
        ("transmission(1, 1 mV,)", q(1, "uS")),
    ],
)
def test_evaluate(text: str, expected: Quantity) -> None:
    got = evaluate(text, NAMES, FUNCS)
    assert got.dim == expected.dim
    assert got.value == pytest.approx(expected.value, rel=1e-12)


def test_unit_continuation_respects_names() -> None:
    # `m` is a name here, so `/m` is a division by the name, not a unit.
    assert evaluate("6/m", {"m": q(3, "kg")}).dim == (0, 0, 0, 0, -1)
    assert evaluate("6/m").dim == (0, 0, 0, -1, 0)
    assert evaluate("2 / m", {"m": 4}).value == 0.5


@pytest.mark.parametrize(
    ("text", "message", "offset"),
    [
        ("mV * 2", "a bare unit 'mV' needs a number, e.g. '1 mV'", 0),
        ("2 * mV", "a bare unit 'mV' needs a number", 4),
        ("gg * 2", "unknown name 'gg'; did you mean 'g'?", 0),
        ("1 + tranmission(1, 2 mV)", "unknown function 'tranmission'; did you mean 'transmission'?", 4),
        ("1 mV + 1 nA", "cannot add voltage '1 mV' and current '1 nA'", 5),
        ("E - g", "cannot subtract voltage '-60 mV' and conductance '0.5 µS'", 2),
        ("1 / 0", "division by zero", 2),
        ("1 mV / (E - E)", "division by zero", 5),
        ("5 mv", "unknown unit 'mv'; did you mean 'mV'", 2),
        ("2 E", "missing operator between number and 'E'", 2),
        ("E E", "missing operator before 'E'", 2),
        ("(1 + 2", "expected ')'", 6),
        ("1 +", "unexpected end of expression", 3),
        ("1 + * 2", "unexpected '*'", 4),
        ("", "empty expression", 0),
        ("1 $ 2", "unexpected character '$'", 2),
        ("transmission(k=1)", "transmission(): ", 0),
        ("transmission(k=1, R=2 mV, z=3)", "unexpected keyword argument 'z'", 0),
        ("transmission(k=1, R=2 nA)", "expected a voltage", 0),
        ("transmission(k=1, k=2)", "keyword argument 'k' repeated", 18),
        ("transmission(k=1, 2)", "positional argument follows keyword argument", 18),
        ("exp(1, 2)", "exp(): ", 0),
        ("exp(1 mV)", "exp() needs a dimensionless argument", 0),
        ("log(0)", "log() needs a positive argument", 0),
        ("sqrt(2 mV)", "fractional dimension", 0),
        ("exp(1000)", "exp(): numeric overflow", 0),
        ("1e308 * 10", "numeric overflow", 6),
        ("1e999", "too large", 0),
        ("min()", "min(): ", 0),
        ("g(2)", "'g' is not a function", 0),
        ("exp", "function 'exp' needs arguments", 0),
        ("2 mV ^ 0.5", "fractional dimension", 5),
        ("(-8) ** 0.5", "non-integer power", 5),
        ("0 ** -1", "division by zero", 2),
    ],
)
def test_errors(text: str, message: str, offset: int) -> None:
    with pytest.raises(ExprError) as e:
        evaluate(text, NAMES, FUNCS)
    assert message in e.value.message
    assert e.value.offset == offset


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    for text in ["(" * 10_000 + "1" + ")" * 10_000, "2^" * 5000 + "2", "-" * 5000 + "1",
                 "exp(" * 1000 + "0" + ")" * 1000, "(" * 10_000]:
        with pytest.raises(ExprError, match="nested too deeply|too many signs"):
            evaluate(text)
    assert evaluate("(" * 50 + "1" + ")" * 50).value == 1
    assert evaluate("1" + " + 1" * 20_000).value == 20_001  # long flat chains are fine


def test_names_in() -> None:
    assert names_in("a * b + f(x, k=y) + pi + 2 mV/ms") == {"a", "b", "x", "y"}
    assert names_in("3") == set()
    assert names_in("g_syn * (E_rev - V_rest)") == {"g_syn", "E_rev", "V_rest"}
    with pytest.raises(ExprError):
        names_in("1 +")


def test_function_return_values() -> None:
    assert evaluate("f()", functions={"f": lambda: 2.5}) == q(2.5)
    with pytest.raises(ExprError, match="not a quantity"):
        evaluate("f()", functions={"f": lambda: "x"})
    with pytest.raises(ExprError, match="not a quantity"):
        evaluate("x", {"x": "oops"})  # type: ignore[dict-item]


def test_error_show() -> None:
    with pytest.raises(ExprError) as e:
        evaluate("1 mV + 1 nA")
    assert e.value.show("1 mV + 1 nA").splitlines()[-1] == "       ^"


# -- robustness -------------------------------------------------------------------------
VALID = [
    "2 mV * 3 + E",
    "transmission(k=1, R=20 mV)",
    "-(g * 2 + 10 nS) / (C / 1 ms)",
    "sqrt(4 m^2) + 45 N/m * 1 mm / 1 N * 1 m",
    "max(min(1 mV, E), 2 ** -k * 1 mV)",
    "exp(-(E + 60 mV) / 5 mV) * 0.05/mV",
]
ALPHABET = "0123456789.eE+-*/^()·,= %_abcgkmnpsuxzCEFNSV µ\t$"


def _check(text: str) -> None:
    try:
        result = evaluate(text, NAMES, FUNCS)
    except (ExprError, UnitError) as e:
        assert isinstance(e.offset, int)
    else:
        assert isinstance(result, Quantity)
        assert math.isfinite(result.value)
    try:
        names_in(text)
    except (ExprError, UnitError):
        pass


@settings(max_examples=120, deadline=None)
@given(st.one_of(st.text(max_size=40), st.text(alphabet=ALPHABET, max_size=60)))
def test_random_text_never_crashes(text: str) -> None:
    _check(text)


@st.composite
def _mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(VALID))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        action = draw(st.sampled_from(["insert", "delete", "replace", "dup"]))
        ch = draw(st.sampled_from(ALPHABET))
        if action == "insert":
            text = text[:i] + ch + text[i:]
        elif action == "delete":
            text = text[:i] + text[i + 1 :]
        elif action == "replace":
            text = text[:i] + ch + text[i + 1 :]
        else:
            text = text[:i] + text[i:] * 2
    return text


@settings(max_examples=150, deadline=None)
@given(_mutated())
def test_mutated_expressions_never_crash(text: str) -> None:
    _check(text)


@pytest.mark.parametrize("text", VALID)
def test_valid_samples_evaluate(text: str) -> None:
    assert isinstance(evaluate(text, NAMES, FUNCS), Quantity)
