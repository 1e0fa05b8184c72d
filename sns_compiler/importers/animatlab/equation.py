"""AnimatLab stimulus equations: which are linear in t, and their slope and offset.

A current stimulus may give its "on" current as an equation in ``t`` (seconds since the stimulus
started; the result in nA). The GUI project stores the infix text (``2*t``), the standalone
simulation the postfix form the simulator evaluates (``20,t,10,/,*``). An equation ``a·t + b``
maps to a ramp; anything else (``cos``, ``t^2``, ``1/t``) is reported as not imported.
"""

from __future__ import annotations

import math
import re

#: a linear form a·t + b, or None when the expression is not linear in t
Linear = tuple[float, float] | None

_FUNCS = {
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "exp": math.exp,
    "sqrt": math.sqrt,
    "abs": abs,
    "ln": math.log,
    "log": math.log10,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
    "sinh": math.sinh,
    "cosh": math.cosh,
    "tanh": math.tanh,
}


class EquationError(ValueError):
    """An equation that cannot be read (not merely non-linear)."""


def _const(x: Linear) -> bool:
    return x is not None and x[0] == 0.0


def _binop(op: str, x: Linear, y: Linear) -> Linear:
    if x is None or y is None:
        return None
    (a1, b1), (a2, b2) = x, y
    if op == "+":
        return (a1 + a2, b1 + b2)
    if op == "-":
        return (a1 - a2, b1 - b2)
    if op == "*":
        if a1 == 0.0:
            return (b1 * a2, b1 * b2)
        if a2 == 0.0:
            return (a1 * b2, b1 * b2)
        return None
    if op == "/":
        if a2 != 0.0 or b2 == 0.0:
            return None
        return (a1 / b2, b1 / b2)
    if op == "^":
        if a2 != 0.0:
            return None
        if a1 == 0.0:
            try:
                return (0.0, float(b1**b2))
            except (OverflowError, ZeroDivisionError, ValueError):
                return None
        if b2 == 1.0:
            return x
        if b2 == 0.0:
            return (0.0, 1.0)
        return None
    raise EquationError(f"unknown operator '{op}'")


def _func(name: str, x: Linear) -> Linear:
    fn = _FUNCS.get(name.lower())
    if fn is None:
        raise EquationError(f"unknown function '{name}'")
    if not _const(x):
        return None
    try:
        return (0.0, float(fn(x[1])))  # type: ignore[index]
    except (ValueError, OverflowError):
        return None


def _number(tok: str) -> Linear:
    try:
        v = float(tok)
    except ValueError:
        raise EquationError(f"'{tok}' is neither a number, t, an operator nor a function") from None
    if not math.isfinite(v):
        raise EquationError(f"'{tok}' is not finite")
    return (0.0, v)


def linear_postfix(text: str) -> Linear:
    """The linear form of a postfix equation (comma-separated tokens), None if not linear."""
    stack: list[Linear] = []
    for raw in text.split(","):
        tok = raw.strip()
        if not tok:
            raise EquationError("an empty token")
        if tok in "+-*/^" and len(tok) == 1:
            if len(stack) < 2:
                raise EquationError(f"operator '{tok}' has too few operands")
            y, x = stack.pop(), stack.pop()
            stack.append(_binop(tok, x, y))
        elif tok.lower() == "t":
            stack.append((1.0, 0.0))
        elif tok.lower() in _FUNCS:
            if not stack:
                raise EquationError(f"function '{tok}' has no operand")
            stack.append(_func(tok, stack.pop()))
        else:
            stack.append(_number(tok))
    if len(stack) != 1:
        raise EquationError(f"{len(stack)} values left on the stack")
    return stack[0]


_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|([A-Za-z_]\w*)|(\S))")


def _tokens(text: str) -> list[str]:
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # pragma: no cover (the pattern matches any non-space)
            raise EquationError(f"cannot read '{text[pos:]}'")
        out.append(m.group(1) or m.group(2) or m.group(3))
        pos = m.end()
    return out


def linear_infix(text: str) -> Linear:
    """The linear form of an infix equation (the GUI's text), None if not linear."""
    toks = _tokens(text)
    pos = 0

    def peek() -> str | None:
        return toks[pos] if pos < len(toks) else None

    def take() -> str:
        nonlocal pos
        if pos >= len(toks):
            raise EquationError("the equation ends early")
        pos += 1
        return toks[pos - 1]

    def expr() -> Linear:
        x = term()
        while peek() in ("+", "-"):
            x = _binop(take(), x, term())
        return x

    def term() -> Linear:
        x = unary()
        while peek() in ("*", "/"):
            x = _binop(take(), x, unary())
        return x

    def unary() -> Linear:
        if peek() in ("+", "-"):
            sign = take()
            x = unary()
            return x if sign == "+" else _binop("*", (0.0, -1.0), x)
        return power()

    def power() -> Linear:
        x = atom()
        if peek() == "^":
            take()
            return _binop("^", x, unary())
        return x

    def atom() -> Linear:
        tok = take()
        if tok == "(":
            x = expr()
            if take() != ")":
                raise EquationError("a '(' is not closed")
            return x
        if tok.lower() == "t":
            return (1.0, 0.0)
        if tok[0].isalpha() or tok[0] == "_":
            if peek() != "(":
                raise EquationError(f"unknown name '{tok}'")
            take()
            x = expr()
            if take() != ")":
                raise EquationError("a '(' is not closed")
            return _func(tok, x)
        return _number(tok)

    result = expr()
    if pos != len(toks):
        raise EquationError(f"unexpected '{toks[pos]}'")
    return result


def linear(text: str, form: str) -> Linear:
    """``linear_postfix`` or ``linear_infix`` by ``form`` ('postfix' or 'infix')."""
    return linear_postfix(text) if form == "postfix" else linear_infix(text)
