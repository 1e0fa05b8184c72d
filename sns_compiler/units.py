"""Physical quantities with dimensions, in one consistent set of canonical units.

Canonical internal units are mV, nA, ms, m and kg. They are mutually consistent, so
µS = nA/mV, nF = nA·ms/mV and 1 N = 1 kg·m/s² = 1e-6 kg·m/ms².  A :class:`Quantity`
always stores its value in these canonical units; :meth:`Quantity.to` and ``str()``
convert for display.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from typing import Any

from .errors import PositionedError

__all__ = [
    "DIMENSIONLESS",
    "DIMENSIONS",
    "Dim",
    "Quantity",
    "UNITS",
    "UnitError",
    "canonical_unit",
    "dim_name",
    "is_unit",
    "parse_quantity",
    "parse_unit",
    "resolve_dim",
    "suggest",
]

#: Exponents over (voltage, current, time, length, mass).
Dim = tuple[int, int, int, int, int]

DIMENSIONLESS: Dim = (0, 0, 0, 0, 0)
_V: Dim = (1, 0, 0, 0, 0)
_I: Dim = (0, 1, 0, 0, 0)
_T: Dim = (0, 0, 1, 0, 0)
_L: Dim = (0, 0, 0, 1, 0)
_M: Dim = (0, 0, 0, 0, 1)


def _mul(a: Dim, b: Dim) -> Dim:
    return tuple(x + y for x, y in zip(a, b))  # type: ignore[return-value]


def _div(a: Dim, b: Dim) -> Dim:
    return tuple(x - y for x, y in zip(a, b))  # type: ignore[return-value]


def _pow(a: Dim, n: int) -> Dim:
    return tuple(x * n for x in a)  # type: ignore[return-value]


_FORCE = _div(_mul(_M, _L), _pow(_T, 2))
_TORQUE = _mul(_FORCE, _L)

#: Named dimensions. When several names share a dimension, the first one is its name.
DIMENSIONS: dict[str, Dim] = {
    "dimensionless": DIMENSIONLESS,
    "voltage": _V,
    "current": _I,
    "time": _T,
    "conductance": _div(_I, _V),
    "capacitance": _div(_mul(_I, _T), _V),
    "resistance": _div(_V, _I),
    "per_voltage": _pow(_V, -1),
    "rate": _pow(_T, -1),
    "voltage_rate": _div(_V, _T),
    "current_rate": _div(_I, _T),
    "length": _L,
    "mass": _M,
    "area": _pow(_L, 2),
    "speed": _div(_L, _T),
    "acceleration": _div(_L, _pow(_T, 2)),
    "force": _FORCE,
    "stiffness": _div(_FORCE, _L),
    "damping": _div(_mul(_FORCE, _T), _L),
    "torque": _TORQUE,
    "angular_damping": _mul(_TORQUE, _T),
    "inertia": _mul(_M, _pow(_L, 2)),
    # Aliases (radians are dimensionless).
    "angle": DIMENSIONLESS,
    "angular_stiffness": _TORQUE,
    "current_per_angle": _I,
    "velocity": _div(_L, _T),
    "angular_velocity": _pow(_T, -1),
    "frequency": _pow(_T, -1),
}

# Display unit per dimension name; ASCII-free "µ" is used for micro.
_DISPLAY: dict[str, str] = {
    "dimensionless": "",
    "voltage": "mV",
    "current": "nA",
    "time": "ms",
    "conductance": "µS",
    "capacitance": "nF",
    "resistance": "mV/nA",
    "per_voltage": "1/mV",
    "rate": "1/ms",
    "voltage_rate": "mV/ms",
    "current_rate": "nA/ms",
    "length": "m",
    "mass": "kg",
    "area": "m^2",
    "speed": "m/s",
    "acceleration": "m/s^2",
    "force": "N",
    "stiffness": "N/m",
    "damping": "N·s/m",
    "torque": "N·m",
    "angular_damping": "N·m·s",
    "inertia": "kg·m^2",
    "angle": "rad",
    "angular_stiffness": "N·m/rad",
    "current_per_angle": "nA/rad",
    "velocity": "m/s",
    "angular_velocity": "rad/s",
    "frequency": "Hz",
}

_EXAMPLES: dict[str, str] = {
    "dimensionless": "0.5",
    "voltage": "-60 mV",
    "current": "10 nA",
    "time": "5 ms",
    "conductance": "1 uS",
    "capacitance": "5 nF",
    "per_voltage": "0.05 /mV",
    "rate": "0.1 /ms",
    "length": "0.1 m",
    "mass": "0.5 kg",
    "force": "1 N",
    "stiffness": "45 N/m",
    "damping": "0.1 N*s/m",
    "torque": "0.5 N*m",
    "angle": "30 deg",
    "angular_stiffness": "2 N*m/rad",
    "current_per_angle": "10 nA/rad",
}

_BASE_NAMES = ("voltage", "current", "time", "length", "mass")
_BASE_UNITS = ("mV", "nA", "ms", "m", "kg")

_MICRO = ("u", "µ", "μ")  # ASCII u, MICRO SIGN U+00B5, GREEK MU U+03BC


def _build_units() -> dict[str, tuple[float, Dim]]:
    cond = DIMENSIONS["conductance"]
    cap = DIMENSIONS["capacitance"]
    rate = DIMENSIONS["rate"]
    table: dict[str, tuple[float, Dim]] = {
        "V": (1e3, _V),
        "mV": (1.0, _V),
        "A": (1e9, _I),
        "mA": (1e6, _I),
        "nA": (1.0, _I),
        "pA": (1e-3, _I),
        "s": (1e3, _T),
        "ms": (1.0, _T),
        "S": (1e6, cond),
        "mS": (1e3, cond),
        "nS": (1e-3, cond),
        "pS": (1e-6, cond),
        "F": (1e9, cap),
        "nF": (1.0, cap),
        "pF": (1e-3, cap),
        "m": (1.0, _L),
        "cm": (1e-2, _L),
        "mm": (1e-3, _L),
        "kg": (1.0, _M),
        "g": (1e-3, _M),
        "mg": (1e-6, _M),
        "N": (1e-6, _FORCE),
        "mN": (1e-9, _FORCE),
        "rad": (1.0, DIMENSIONLESS),
        "deg": (math.pi / 180.0, DIMENSIONLESS),
        "Hz": (1e-3, rate),
        "kHz": (1.0, rate),
        "%": (0.01, DIMENSIONLESS),
    }
    micro = {
        "V": (1e-3, _V),
        "A": (1e3, _I),
        "s": (1e-3, _T),
        "S": (1.0, cond),
        "F": (1e3, cap),
        "m": (1e-6, _L),
        "N": (1e-12, _FORCE),
    }
    for base, entry in micro.items():
        for prefix in _MICRO:
            table[prefix + base] = entry
    return table


#: Unit name -> (factor to canonical units, dimension).
UNITS: dict[str, tuple[float, Dim]] = _build_units()


class UnitError(PositionedError):
    """A unit or dimension problem; ``offset`` is the 0-based position in the input text."""


def suggest(word: str, candidates: Any) -> str:
    """A " did you mean ...?" suffix for ``word`` among ``candidates`` ('' if none is close)."""
    cands = sorted({str(c) for c in candidates})
    exact_ci = [c for c in cands if c.lower() == word.lower() and c != word]
    close = difflib.get_close_matches(word, cands, n=3, cutoff=0.6)
    picks = list(dict.fromkeys(exact_ci + close))[:3]
    if not picks:
        return ""
    quoted = [f"'{p}'" for p in picks]
    if len(quoted) == 1:
        return f"; did you mean {quoted[0]}?"
    return f"; did you mean {', '.join(quoted[:-1])} or {quoted[-1]}?"


def is_unit(name: str) -> bool:
    """True if ``name`` is a single unit in the unit table."""
    return name in UNITS


def dim_name(dim: Dim) -> str:
    """Name of a dimension ("conductance"), or a formula such as "voltage^2·current/time"."""
    dim = tuple(dim)  # type: ignore[assignment]
    for name, d in DIMENSIONS.items():
        if d == dim:
            return name
    return _formula(dim, _BASE_NAMES) or "dimensionless"


def _formula(dim: Dim, bases: tuple[str, ...]) -> str:
    num = [b + (f"^{e}" if e != 1 else "") for b, e in zip(bases, dim) if e > 0]
    den = [b + (f"^{-e}" if e != -1 else "") for b, e in zip(bases, dim) if e < 0]
    if not num and not den:
        return ""
    head = "·".join(num) if num else "1"
    return head + "".join("/" + d for d in den)


def canonical_unit(dim: Dim) -> str:
    """Display unit for a dimension ("mV", "µS", "1/mV", "N/m", ...; "" if dimensionless)."""
    dim = tuple(dim)  # type: ignore[assignment]
    for name, d in DIMENSIONS.items():
        if d == dim:
            return _DISPLAY[name]
    # Base canonical units all have factor 1, so this formula is exact.
    return _formula(dim, _BASE_UNITS)


def resolve_dim(expected: Dim | str) -> Dim:
    """A dimension from a Dim tuple or a name in :data:`DIMENSIONS`.

    Raises UnitError for an unknown name (with close names suggested) or a tuple that does not
    have 5 exponents.
    """
    if isinstance(expected, str):
        try:
            return DIMENSIONS[expected]
        except KeyError:
            raise UnitError(f"unknown dimension '{expected}'" + suggest(expected, DIMENSIONS)) from None
    dim = tuple(int(x) for x in expected)
    if len(dim) != 5:
        raise UnitError(f"a dimension needs 5 exponents, got {expected!r}")
    return dim  # type: ignore[return-value]


def _fmt(value: float) -> str:
    return f"{value:.12g}"


def _check_finite(value: float, what: str = "result") -> float:
    if not math.isfinite(value):
        raise UnitError(f"{what} is not a finite number ({value})")
    return value


@dataclass(frozen=True)
class Quantity:
    """A value in canonical units (mV, nA, ms, m, kg) with its dimension."""

    value: float
    dim: Dim = DIMENSIONLESS

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", float(self.value))
        object.__setattr__(self, "dim", tuple(int(x) for x in self.dim))

    @classmethod
    def of(cls, value: float, unit: str = "") -> Quantity:
        """A value given in an arbitrary unit: ``Quantity.of(2, "s").value`` is 2000.0 (ms).

        Raises UnitError if ``unit`` does not parse (:func:`parse_unit`).
        """
        if unit in ("", "1"):
            return cls(float(value), DIMENSIONLESS)
        factor, dim = parse_unit(unit)
        return cls(float(value) * factor, dim)

    @property
    def is_dimensionless(self) -> bool:
        """True for pure numbers (including angles and percentages)."""
        return self.dim == DIMENSIONLESS

    def to(self, unit: str) -> float:
        """The value expressed in ``unit``: ``parse_quantity("2 s").to("ms")`` is 2000.0.

        Raises UnitError if ``unit`` does not parse or has another dimension.
        """
        if unit in ("", "1"):
            factor, dim = 1.0, DIMENSIONLESS
        else:
            factor, dim = parse_unit(unit)
        if dim != self.dim:
            raise UnitError(f"cannot express {dim_name(self.dim)} '{self}' in '{unit}' ({dim_name(dim)})")
        return self.value / factor

    def require(self, expected: Dim | str) -> Quantity:
        """Return self, or raise UnitError if its dimension is not ``expected``."""
        dim = resolve_dim(expected)
        if dim != self.dim:
            name = expected if isinstance(expected, str) else dim_name(dim)
            raise UnitError(_mismatch(name, dim, self.dim, str(self)))
        return self

    # -- arithmetic -------------------------------------------------------------------
    @staticmethod
    def _coerce(other: Any) -> Quantity | None:
        if isinstance(other, Quantity):
            return other
        if isinstance(other, int | float) and not isinstance(other, bool):
            return Quantity(float(other), DIMENSIONLESS)
        return None

    def _same(self, other: Quantity, verb: str) -> None:
        if other.dim != self.dim:
            raise UnitError(
                f"cannot {verb} {dim_name(self.dim)} '{self}' and {dim_name(other.dim)} '{other}'"
            )

    def __add__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        self._same(o, "add")
        return Quantity(self.value + o.value, self.dim)

    def __radd__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return o + self

    def __sub__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        self._same(o, "subtract")
        return Quantity(self.value - o.value, self.dim)

    def __rsub__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return o - self

    def __mul__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return Quantity(self.value * o.value, _mul(self.dim, o.dim))

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        if o.value == 0.0:
            raise ZeroDivisionError("division by zero")
        return Quantity(self.value / o.value, _div(self.dim, o.dim))

    def __rtruediv__(self, other: Any) -> Quantity:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return o / self

    def __pow__(self, exponent: Any) -> Quantity:
        """Integer powers of any quantity; fractional powers if the dims stay integral."""
        e = self._coerce(exponent)
        if e is None:
            return NotImplemented
        if not e.is_dimensionless:
            raise UnitError(f"an exponent must be dimensionless, got {dim_name(e.dim)} '{e}'")
        n = e.value
        new_dim = []
        for x in self.dim:
            d = x * n
            if abs(d - round(d)) > 1e-9:
                raise UnitError(
                    f"cannot raise {dim_name(self.dim)} '{self}' to the power {_fmt(n)}: "
                    "the result would have a fractional dimension"
                )
            if abs(d) > _MAX_DIM:
                raise UnitError(f"the power {_fmt(n)} of {dim_name(self.dim)} is too large")
            new_dim.append(int(round(d)))
        if self.value < 0 and not float(n).is_integer():
            raise UnitError(f"cannot raise negative '{self}' to a non-integer power {_fmt(n)}")
        if self.value == 0 and n < 0:
            raise ZeroDivisionError("zero raised to a negative power")
        try:
            value = self.value ** (int(n) if float(n).is_integer() and abs(n) < 1e6 else n)
        except OverflowError:
            raise UnitError("numeric overflow in power") from None
        return Quantity(float(value), tuple(new_dim))  # type: ignore[arg-type]

    def __rpow__(self, base: Any) -> Quantity:
        b = self._coerce(base)
        if b is None:
            return NotImplemented
        return b**self

    def __neg__(self) -> Quantity:
        return Quantity(-self.value, self.dim)

    def __pos__(self) -> Quantity:
        return self

    def __abs__(self) -> Quantity:
        return Quantity(abs(self.value), self.dim)

    def __float__(self) -> float:
        if not self.is_dimensionless:
            raise UnitError(f"{dim_name(self.dim)} '{self}' is not a plain number")
        return self.value

    # -- comparisons ------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return self.dim == o.dim and self.value == o.value

    def __hash__(self) -> int:
        return hash(self.value) if self.is_dimensionless else hash((self.value, self.dim))

    def _cmp(self, other: Any) -> Quantity | None:
        o = self._coerce(other)
        if o is not None:
            self._same(o, "compare")
        return o

    def __lt__(self, other: Any) -> bool:
        o = self._cmp(other)
        return NotImplemented if o is None else self.value < o.value

    def __le__(self, other: Any) -> bool:
        o = self._cmp(other)
        return NotImplemented if o is None else self.value <= o.value

    def __gt__(self, other: Any) -> bool:
        o = self._cmp(other)
        return NotImplemented if o is None else self.value > o.value

    def __ge__(self, other: Any) -> bool:
        o = self._cmp(other)
        return NotImplemented if o is None else self.value >= o.value

    def __str__(self) -> str:
        unit = canonical_unit(self.dim)
        if not unit:
            return _fmt(self.value)
        factor, _ = parse_unit(unit)
        shown = unit[1:] if unit.startswith("1/") else unit  # "0.05 /mV", not "0.05 1/mV"
        return f"{_fmt(self.value / factor)} {shown}"


# -- parsing ----------------------------------------------------------------------------
_UNIT_NAME = re.compile(r"%|[^\W\d]\w*")
_EXPONENT = re.compile(r"(\^|\*\*)\s*([+-]?[0-9]+)")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_MAX_EXPONENT = 12
_MAX_DIM = 64


def _skip_ws(text: str, i: int) -> int:
    while i < len(text) and text[i].isspace():
        i += 1
    return i


def _parse_unit(text: str, base: int = 0) -> tuple[float, Dim]:
    """Parse a unit expression; error offsets are shifted by ``base``."""
    factor = 1.0
    dim = DIMENSIONLESS
    i = _skip_ws(text, 0)
    if i >= len(text):
        raise UnitError("empty unit", base + i)
    op = "*"
    if text[i] == "1":
        j = _skip_ws(text, i + 1)
        if j >= len(text):
            return 1.0, DIMENSIONLESS
        if text[j] != "/":
            raise UnitError(f"unexpected {text[j]!r} in unit '{text.strip()}'", base + j)
        op, i = "/", j + 1
    elif text[i] == "/":
        op, i = "/", i + 1
    while True:
        i = _skip_ws(text, i)
        m = _UNIT_NAME.match(text, i)
        if m is None:
            if i >= len(text):
                raise UnitError(f"unit '{text.strip()}' ends with an operator", base + i)
            raise UnitError(f"expected a unit name, found {text[i]!r}", base + i)
        name = m.group()
        if name not in UNITS:
            raise UnitError(f"unknown unit '{name}'" + suggest(name, UNITS), base + i)
        f, d = UNITS[name]
        i = m.end()
        em = _EXPONENT.match(text, i)
        if em:
            n = int(em.group(2))
            if abs(n) > _MAX_EXPONENT:
                raise UnitError(f"unit exponent {n} is too large", base + em.start(2))
            f, d = f**n, _pow(d, n)
            i = em.end()
        if op == "*":
            factor, dim = factor * f, _mul(dim, d)
        else:
            factor, dim = factor / f, _div(dim, d)
        i = _skip_ws(text, i)
        if i >= len(text):
            return factor, dim
        ch = text[i]
        if ch in "*·":
            op = "*"
        elif ch == "/":
            op = "/"
        else:
            raise UnitError(f"unexpected {ch!r} in unit '{text.strip()}'", base + i)
        i += 1


def parse_unit(text: str) -> tuple[float, Dim]:
    """Parse a unit expression into (factor to canonical units, dimension).

    Unit names are joined by ``*``, ``·`` or ``/`` and may carry integer exponents (``^2``
    or ``**2``); a leading ``1/`` or ``/`` inverts the first unit. Evaluation is strictly
    left to right, so ``N/m*s`` means ``(N/m)*s`` and ``N/m/s`` means ``N/(m*s)``.
    ``parse_unit("uS")`` is ``(1.0, DIMENSIONS["conductance"])``: 1 µS is 1 nA/mV;
    ``parse_unit("s")`` is ``(1000.0, DIMENSIONS["time"])``.

    Raises:
        UnitError: an unknown unit name (with close names suggested), a stray character or a
            dangling operator (``offset`` at it), an exponent beyond ±12, or a non-string.
    """
    if not isinstance(text, str):
        raise UnitError(f"a unit must be a string, got {type(text).__name__}")
    return _parse_unit(text)


def _article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def _mismatch(exp_name: str, exp_dim: Dim, found: Dim, text: str) -> str:
    example = _EXAMPLES.get(exp_name)
    if example is None:
        unit = canonical_unit(exp_dim)
        example = f"1 {unit}" if unit else "1"
    return f"expected {_article(exp_name)} {exp_name} such as '{example}', found {dim_name(found)} '{text}'"


def parse_quantity(text: Any, expected: Dim | str | None = None) -> Quantity:
    """Parse ``"5 nF"``, ``"-60 mV"``, ``"0.05 /mV"``, ``"45 N/m"``, ``"0.5"`` or a number.

    Python ints/floats are dimensionless. With ``expected`` (a Dim or a name in
    :data:`DIMENSIONS`) the dimension is checked. The result is in canonical units:
    ``parse_quantity("1 s").value`` is 1000.0 (ms), ``parse_quantity("5 pF").value`` is 0.005 (nF).
    A :class:`Quantity` is accepted as it is.

    Raises:
        UnitError: an empty or malformed text, a bare unit without a number, a non-finite value,
            an unknown unit, or a dimension other than ``expected`` (the message names the
            dimension found and gives an example of the one expected; ``offset`` points at the
            unit).
    """
    exp_dim = resolve_dim(expected) if expected is not None else None
    unit_at = 0
    if isinstance(text, Quantity):
        q = text
        shown = str(text)
    elif isinstance(text, int | float) and not isinstance(text, bool):
        q = Quantity(_check_finite(float(text), "value"), DIMENSIONLESS)
        shown = _fmt(float(text))
    elif isinstance(text, str):
        shown = text.strip()
        q, unit_at = _parse_quantity_str(text)
    else:
        raise UnitError(f"expected a number with a unit such as '5 nF', got {text!r}")
    if exp_dim is not None and q.dim != exp_dim:
        name = expected if isinstance(expected, str) else dim_name(exp_dim)
        raise UnitError(_mismatch(name, exp_dim, q.dim, shown), unit_at)
    return q


def _parse_quantity_str(text: str) -> tuple[Quantity, int]:
    start = _skip_ws(text, 0)
    if start >= len(text):
        raise UnitError("empty quantity: expected a number with a unit, e.g. '5 nF'", start)
    m = _NUMBER.match(text, start)
    if m is None:
        rest = text[start:].strip()
        try:
            _parse_unit(rest)
        except UnitError:
            raise UnitError(f"expected a number with a unit, e.g. '5 nF', found '{rest}'", start) from None
        raise UnitError(f"a bare unit '{rest}' needs a number, e.g. '1 {rest}'", start)
    value = _check_finite(float(m.group()), "number")
    unit_at = _skip_ws(text, m.end())
    if unit_at >= len(text):
        return Quantity(value, DIMENSIONLESS), 0
    factor, dim = _parse_unit(text[unit_at:], unit_at)
    return Quantity(_check_finite(value * factor, "value"), dim), unit_at
