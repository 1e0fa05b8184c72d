"""A small, safe evaluator for arithmetic on quantities with units.

No ``eval``/``exec``/``compile`` and no ``ast``: a hand-written tokenizer and a
recursive-descent parser. Grammar (lowest to highest precedence):

```text
expr    := term (("+" | "-") term)*
term    := unary (("*" | "·" | "/") unary)*
unary   := ("+" | "-")* power
power   := atom (("**" | "^") unary)?          # right associative; -2**2 == -(2**2)
atom    := NUMBER [UNIT] | NAME | NAME "(" args ")" | "(" expr ")"
args    := [arg ("," arg)*] ; arg := expr | NAME "=" expr
```

A unit suffix binds to its number (``2 mV * 3`` is 6 mV). After a number, an identifier
from the unit table is a unit; ``/``, ``*`` or ``·`` followed *immediately* by a unit name
that is not one of ``names`` continues the unit (``0.05/mV``, ``45 N/m``, ``2 N*s/m``), so
``10 nA / 2`` is 5 nA and ``1/m`` is a unit unless ``m`` is a name.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

from .errors import PositionedError
from .units import (
    DIMENSIONLESS,
    UNITS,
    Quantity,
    UnitError,
    _parse_unit,
    dim_name,
    suggest,
)

__all__ = ["BUILTIN_FUNCTIONS", "CONSTANTS", "ExprError", "clear_cache", "evaluate", "names_in", "parse"]

MAX_DEPTH = 100
MAX_LENGTH = 100_000


class ExprError(PositionedError):
    """An error in an expression; ``offset`` is the 0-based position of the offending token."""


# -- built-ins --------------------------------------------------------------------------
def _dimensionless(fn: str, x: Quantity) -> float:
    if not x.is_dimensionless:
        raise UnitError(f"{fn}() needs a dimensionless argument, got {dim_name(x.dim)} '{x}'")
    return x.value


def _exp(x: Quantity) -> Quantity:
    return Quantity(math.exp(_dimensionless("exp", x)))


def _log(x: Quantity) -> Quantity:
    v = _dimensionless("log", x)
    if v <= 0:
        raise UnitError(f"log() needs a positive argument, got {x}")
    return Quantity(math.log(v))


def _sqrt(x: Quantity) -> Quantity:
    if any(d % 2 for d in x.dim):
        raise UnitError(f"sqrt() of {dim_name(x.dim)} '{x}' would have a fractional dimension")
    if x.value < 0:
        raise UnitError(f"sqrt() needs a non-negative argument, got {x}")
    return Quantity(math.sqrt(x.value), tuple(d // 2 for d in x.dim))  # type: ignore[arg-type]


def _extreme(fn: str, pick: Callable[..., Quantity], args: tuple[Quantity, ...]) -> Quantity:
    if not args:
        raise TypeError(f"{fn}() needs at least one argument")
    return pick(args)  # comparisons check the dims


def _min(*args: Quantity) -> Quantity:
    return _extreme("min", min, args)


def _max(*args: Quantity) -> Quantity:
    return _extreme("max", max, args)


def _abs(x: Quantity) -> Quantity:
    return abs(x)


BUILTIN_FUNCTIONS: dict[str, Callable[..., Quantity]] = {
    "exp": _exp,
    "log": _log,
    "sqrt": _sqrt,
    "min": _min,
    "max": _max,
    "abs": _abs,
}
CONSTANTS: dict[str, Quantity] = {"pi": Quantity(math.pi, DIMENSIONLESS)}


# -- tokens -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Tok:
    kind: str  # "num", "name", "op", "end"
    text: str
    offset: int
    value: Quantity | None = None


_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_IDENT = re.compile(r"[^\W\d]\w*")
_UNIT_NAME = re.compile(r"%|[^\W\d]\w*")
_UNIT_EXP = re.compile(r"(?:\^|\*\*)[+-]?[0-9]+")
_OPS2 = ("**",)
_OPS1 = "+-*/^(),=·"


def _skip_ws(text: str, i: int) -> int:
    while i < len(text) and text[i].isspace():
        i += 1
    return i


def _unit_name_at(text: str, i: int, names: Collection[str]) -> re.Match[str] | None:
    m = _UNIT_NAME.match(text, i)
    if m and m.group() in UNITS and m.group() not in names:
        return m
    return None


def _scan_unit(text: str, i: int, names: Collection[str]) -> tuple[int, int] | None:
    """Span (start, end) of a unit suffix after a number ending at ``i``, if any."""
    j = _skip_ws(text, i)
    if j >= len(text):
        return None
    if text[j] in "/*·" and _unit_name_at(text, j + 1, names):
        start = j if text[j] == "/" else j + 1
        pos = j + 1
    else:
        m = _UNIT_NAME.match(text, j)
        if not m or m.group() not in UNITS:
            return None
        start = pos = j
    end = pos
    while True:
        m = _UNIT_NAME.match(text, pos)
        assert m is not None
        end = m.end()
        em = _UNIT_EXP.match(text, end)
        if em:
            end = em.end()
        k = _skip_ws(text, end)
        if k < len(text) and text[k] in "/*·" and _unit_name_at(text, k + 1, names):
            pos = k + 1
            continue
        return start, end


def _tokenize(text: str, names: Collection[str], functions: Collection[str]) -> list[_Tok]:
    toks: list[_Tok] = []
    i = 0
    n = len(text)
    while True:
        i = _skip_ws(text, i)
        if i >= n:
            toks.append(_Tok("end", "", n))
            return toks
        ch = text[i]
        m = _NUMBER.match(text, i)
        if m:
            value = float(m.group())
            if not math.isfinite(value):
                raise ExprError(f"number '{m.group()}' is too large", i)
            q = Quantity(value, DIMENSIONLESS)
            end = m.end()
            span = _scan_unit(text, end, names)
            if span is not None:
                start, end = span
                try:
                    factor, dim = _parse_unit(text[start:end], start)
                except UnitError as e:
                    raise ExprError(e.message, e.offset) from None
                v = value * factor
                if not math.isfinite(v):
                    raise ExprError(f"number '{text[i:end]}' is too large", i)
                q = Quantity(v, dim)
            else:
                _check_after_number(text, end, names, functions)
            toks.append(_Tok("num", text[i:end], i, q))
            i = end
            continue
        m = _IDENT.match(text, i)
        if m:
            toks.append(_Tok("name", m.group(), i))
            i = m.end()
            continue
        if text.startswith("**", i):
            toks.append(_Tok("op", "**", i))
            i += 2
            continue
        if ch in _OPS1:
            toks.append(_Tok("op", "*" if ch == "·" else ch, i))
            i += 1
            continue
        raise ExprError(f"unexpected character {ch!r}", i)


def _check_after_number(text: str, end: int, names: Collection[str], functions: Collection[str]) -> None:
    """Reject an identifier right after a number that is not a unit."""
    j = _skip_ws(text, end)
    m = _UNIT_NAME.match(text, j)
    if not m:
        return
    word = m.group()
    if word in names or word in functions or word in CONSTANTS:
        raise ExprError(f"missing operator between number and '{word}'", j)
    raise ExprError(f"unknown unit '{word}'" + suggest(word, UNITS), j)


# -- syntax tree ------------------------------------------------------------------------
@dataclass
class _Num:
    value: Quantity
    offset: int


@dataclass
class _Name:
    name: str
    offset: int


@dataclass
class _Unary:
    op: str
    operand: Any
    offset: int


@dataclass
class _Chain:
    """A left-associative chain ``first op1 x1 op2 x2 ...`` (kept flat to bound depth)."""

    first: Any
    rest: list[tuple[str, int, Any]] = field(default_factory=list)


@dataclass
class _Pow:
    base: Any
    exponent: Any
    offset: int


@dataclass
class _Call:
    name: str
    offset: int
    args: list[Any]
    kwargs: list[tuple[str, int, Any]]


class _Parser:
    def __init__(self, text: str, toks: list[_Tok]) -> None:
        self.text = text
        self.toks = toks
        self.pos = 0
        self.depth = 0

    @property
    def tok(self) -> _Tok:
        return self.toks[self.pos]

    def next(self) -> _Tok:
        t = self.toks[self.pos]
        if t.kind != "end":
            self.pos += 1
        return t

    def is_op(self, *ops: str) -> bool:
        return self.tok.kind == "op" and self.tok.text in ops

    def fail(self, t: _Tok | None = None) -> ExprError:
        t = t or self.tok
        if t.kind == "end":
            return ExprError("unexpected end of expression", t.offset)
        return ExprError(f"unexpected '{t.text}'", t.offset)

    def expect(self, op: str) -> _Tok:
        if not self.is_op(op):
            if self.tok.kind == "end":
                raise ExprError(f"expected '{op}' before the end of the expression", self.tok.offset)
            raise ExprError(f"expected '{op}', found '{self.tok.text}'", self.tok.offset)
        return self.next()

    def enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError(f"expression is nested too deeply (over {MAX_DEPTH})", self.tok.offset)

    def parse(self) -> Any:
        node = self.expr()
        if self.tok.kind != "end":
            if self.tok.kind in ("num", "name"):
                raise ExprError(f"missing operator before '{self.tok.text}'", self.tok.offset)
            raise self.fail()
        return node

    def expr(self) -> Any:
        node = _Chain(self.term())
        while self.is_op("+", "-"):
            t = self.next()
            node.rest.append((t.text, t.offset, self.term()))
        return node.first if not node.rest else node

    def term(self) -> Any:
        node = _Chain(self.unary())
        while self.is_op("*", "/"):
            t = self.next()
            node.rest.append((t.text, t.offset, self.unary()))
        return node.first if not node.rest else node

    def unary(self) -> Any:
        signs: list[_Tok] = []
        while self.is_op("+", "-"):
            signs.append(self.next())
            if len(signs) > MAX_DEPTH:
                raise ExprError("too many signs in a row", signs[-1].offset)
        node = self.power()
        for s in reversed(signs):
            node = _Unary(s.text, node, s.offset)
        return node

    def power(self) -> Any:
        base = self.atom()
        if self.is_op("**", "^"):
            t = self.next()
            self.enter()
            try:
                return _Pow(base, self.unary(), t.offset)
            finally:
                self.depth -= 1
        return base

    def atom(self) -> Any:
        t = self.tok
        if t.kind == "num":
            self.next()
            assert t.value is not None
            return _Num(t.value, t.offset)
        if t.kind == "name":
            self.next()
            if self.is_op("("):
                return self.call(t)
            return _Name(t.text, t.offset)
        if self.is_op("("):
            self.next()
            self.enter()
            try:
                node = self.expr()
            finally:
                self.depth -= 1
            self.expect(")")
            return node
        raise self.fail()

    def call(self, name: _Tok) -> _Call:
        self.expect("(")
        args: list[Any] = []
        kwargs: list[tuple[str, int, Any]] = []
        self.enter()
        try:
            if not self.is_op(")"):
                while True:
                    t = self.tok
                    nxt = self.toks[self.pos + 1] if t.kind == "name" else None
                    if nxt is not None and nxt.kind == "op" and nxt.text == "=":
                        self.next()
                        self.next()
                        if any(k == t.text for k, _, _ in kwargs):
                            raise ExprError(f"keyword argument '{t.text}' repeated", t.offset)
                        kwargs.append((t.text, t.offset, self.expr()))
                    else:
                        if kwargs:
                            raise ExprError("positional argument follows keyword argument", t.offset)
                        args.append(self.expr())
                    if self.is_op(","):
                        self.next()
                        if self.is_op(")"):
                            break
                        continue
                    break
        finally:
            self.depth -= 1
        self.expect(")")
        return _Call(name.text, name.offset, args, kwargs)


#: parsed syntax trees by (text, the names that are also unit names and occur in it): a tree
#: depends on ``names`` only where a name shadows a unit suffix, and on ``functions`` only through
#: the wording of errors, which are never cached. Trees are never modified once built.
_PARSED: dict[tuple[str, frozenset[str]], Any] = {}
_NAMES_IN: dict[str, frozenset[str]] = {}
#: the words of a text that are unit names (those a name of the same spelling would shadow)
_UNIT_WORDS: dict[str, frozenset[str]] = {}
_NONE: frozenset[str] = frozenset()
#: entries kept at most (the cache is emptied when full)
PARSE_CACHE_SIZE = 100_000
"""Most parsed expressions kept (the cache is emptied when full)."""


def parse(text: str, names: Collection[str] = (), functions: Collection[str] = ()) -> Any:
    """Parse ``text`` into an (opaque) syntax tree; ``names`` affect unit suffixes only.

    Successful parses are cached (see ``_PARSED``): elaborating a network evaluates the same
    few expressions in every instance of a template."""
    if not isinstance(text, str):
        raise ExprError(f"an expression must be a string, got {type(text).__name__}")
    units = _UNIT_WORDS.get(text)
    if units is None:
        units = frozenset(w for w in _UNIT_NAME.findall(text) if w in UNITS)
        if len(_UNIT_WORDS) >= PARSE_CACHE_SIZE:
            _UNIT_WORDS.clear()
        _UNIT_WORDS[text] = units
    key = (text, frozenset(u for u in units if u in names) if units else _NONE)
    tree = _PARSED.get(key)
    if tree is not None:
        return tree
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression is longer than {MAX_LENGTH} characters", MAX_LENGTH)
    if not text.strip():
        raise ExprError("empty expression", 0)
    toks = _tokenize(text, names, set(functions) | set(BUILTIN_FUNCTIONS))
    tree = _Parser(text, toks).parse()
    if len(_PARSED) >= PARSE_CACHE_SIZE:
        _PARSED.clear()
    _PARSED[key] = tree
    return tree


def clear_cache() -> None:
    """Forget every cached parse (for measurements)."""
    _PARSED.clear()
    _NAMES_IN.clear()
    _UNIT_WORDS.clear()


# -- evaluation -------------------------------------------------------------------------
def _as_quantity(value: Any, what: str, offset: int) -> Quantity:
    if isinstance(value, Quantity):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool):
        return Quantity(float(value), DIMENSIONLESS)
    raise ExprError(f"{what} is a {type(value).__name__}, not a quantity", offset)


def _finite(q: Quantity, offset: int) -> Quantity:
    if not math.isfinite(q.value):
        raise ExprError("numeric overflow: the result is not a finite number", offset)
    return q


class _Evaluator:
    def __init__(self, names: Mapping[str, Any], functions: Mapping[str, Callable[..., Any]]) -> None:
        self.names = names
        self.functions = functions

    def name(self, node: _Name) -> Quantity:
        n = node.name
        if n in self.names:
            return _as_quantity(self.names[n], f"name '{n}'", node.offset)
        if n in CONSTANTS:
            return CONSTANTS[n]
        if n in UNITS:
            raise ExprError(f"a bare unit '{n}' needs a number, e.g. '1 {n}'", node.offset)
        if n in self.functions:
            raise ExprError(f"function '{n}' needs arguments, e.g. '{n}(...)'", node.offset)
        avail = set(self.names) | set(CONSTANTS)
        raise ExprError(f"unknown name '{n}'" + suggest(n, avail), node.offset)

    def binary(self, op: str, a: Quantity, b: Quantity, offset: int) -> Quantity:
        try:
            if op == "+":
                r = a + b
            elif op == "-":
                r = a - b
            elif op == "*":
                r = a * b
            elif op == "/":
                r = a / b
            else:
                r = a**b
        except ZeroDivisionError:
            raise ExprError("division by zero", offset) from None
        except OverflowError:
            raise ExprError("numeric overflow", offset) from None
        except UnitError as e:
            raise ExprError(e.message, offset) from None
        return _finite(r, offset)

    def call(self, node: _Call) -> Quantity:
        fn = self.functions.get(node.name)
        if fn is None:
            if node.name in self.names or node.name in CONSTANTS:
                raise ExprError(f"'{node.name}' is not a function", node.offset)
            raise ExprError(
                f"unknown function '{node.name}'" + suggest(node.name, self.functions),
                node.offset,
            )
        args = [self.eval(a) for a in node.args]
        kwargs = {k: self.eval(v) for k, _, v in node.kwargs}
        try:
            result = fn(*args, **kwargs)
        except ExprError as e:
            raise ExprError(f"{node.name}(): {e.message}", node.offset) from None
        except ZeroDivisionError:
            raise ExprError(f"{node.name}(): division by zero", node.offset) from None
        except OverflowError:
            raise ExprError(f"{node.name}(): numeric overflow", node.offset) from None
        except (TypeError, ValueError, ArithmeticError) as e:
            msg = str(e) or type(e).__name__
            if isinstance(e, TypeError):
                msg = msg.replace(getattr(fn, "__name__", node.name) + "()", "").strip()
            raise ExprError(f"{node.name}(): {msg}", node.offset) from None
        q = _as_quantity(result, f"the result of {node.name}()", node.offset)
        return _finite(q, node.offset)

    def eval(self, node: Any) -> Quantity:
        if isinstance(node, _Num):
            return node.value
        if isinstance(node, _Name):
            return self.name(node)
        if isinstance(node, _Chain):
            acc = self.eval(node.first)
            for op, offset, sub in node.rest:
                acc = self.binary(op, acc, self.eval(sub), offset)
            return acc
        if isinstance(node, _Unary):
            v = self.eval(node.operand)
            return -v if node.op == "-" else v
        if isinstance(node, _Pow):
            base = self.eval(node.base)
            return self.binary("**", base, self.eval(node.exponent), node.offset)
        if isinstance(node, _Call):
            return self.call(node)
        raise AssertionError(f"unknown node {node!r}")


def evaluate(
    text: str,
    names: Mapping[str, Quantity | float] | None = None,
    functions: Mapping[str, Callable[..., Quantity]] | None = None,
) -> Quantity:
    """Evaluate an arithmetic expression on quantities, e.g. ``"2 * g + 10 nS"``.

    Args:
        text: the expression (grammar in the module docstring).
        names: values of the free names: Quantities, or plain numbers (dimensionless).
        functions: extra functions, called with Quantity arguments (keyword arguments for
            ``name=value``), returning a Quantity or a number (dimensionless). They extend the
            built-ins exp, log, sqrt, min, max, abs; ``pi`` is predefined.

    Returns:
        The value in canonical units (mV, nA, µS, nF, ms, ...) with its dimension.

    Raises:
        ExprError: (a ValueError) with ``message`` and the character ``offset`` of the problem:
            a syntax error, an unknown name or function, mismatched units, a non-finite result,
            an expression too long or too deeply nested.
    """
    names = names or {}
    funcs: dict[str, Callable[..., Any]] = dict(BUILTIN_FUNCTIONS)
    funcs.update(functions or {})
    try:
        tree = parse(text, names, funcs)
        return _Evaluator(names, funcs).eval(tree)
    except RecursionError:  # safety net; MAX_DEPTH normally stops this first
        raise ExprError("expression is nested too deeply", 0) from None


def names_in(text: str) -> set[str]:
    """The free names ``text`` uses (not function names, keywords, ``pi`` or unit suffixes)."""
    cached = _NAMES_IN.get(text) if isinstance(text, str) else None
    if cached is not None:
        return set(cached)
    try:
        tree = parse(text)
    except RecursionError:
        raise ExprError("expression is nested too deeply", 0) from None
    found: set[str] = set()
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, _Name):
            if node.name not in CONSTANTS:
                found.add(node.name)
        elif isinstance(node, _Chain):
            stack.append(node.first)
            stack.extend(sub for _, _, sub in node.rest)
        elif isinstance(node, _Unary):
            stack.append(node.operand)
        elif isinstance(node, _Pow):
            stack.extend((node.base, node.exponent))
        elif isinstance(node, _Call):
            stack.extend(node.args)
            stack.extend(v for _, _, v in node.kwargs)
    if len(_NAMES_IN) >= PARSE_CACHE_SIZE:
        _NAMES_IN.clear()
    _NAMES_IN[text] = frozenset(found)
    return found
