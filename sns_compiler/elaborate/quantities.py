"""Quantities and parameters: every field value is evaluated here, unit-checked and converted.

Expressions go through the safe evaluator (:mod:`sns_compiler.expr`, parses cached); design rules
(:mod:`sns_compiler.rules`) are callable with the dimensions their ``@rule`` declares, and the
arguments a file omits are filled from the neurons and synapse a rule applies to.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import rules as rules_mod
from ..errors import ErrorCollector, Loc, did_you_mean
from ..expr import ExprError, evaluate, names_in
from ..loader import Source
from ..models import ParamSpec
from ..rules import RuleError
from ..units import DIMENSIONS, Quantity, UnitError, dim_name, parse_quantity, resolve_dim
from .results import Raw


class _RuleContext:
    """Fills rule arguments the YAML omits from the synapse and neurons it applies to."""

    def __init__(self) -> None:
        self.values: dict[str, float] = {}
        self.used = False


def _rule_functions(ctx: _RuleContext) -> dict[str, Callable[..., Quantity]]:
    return {name: _wrap_rule(sig, ctx) for name, sig in rules_mod.SIGNATURES.items()}


def _wrap_rule(signature: rules_mod.Signature, ctx: _RuleContext) -> Callable[..., Quantity]:
    """The rule as an expression function: keyword Quantities checked against the rule's declared
    argument dimensions, omitted arguments filled from ``ctx``, the result in its dimension."""
    name, fn = signature.name, signature.fn
    params = inspect.signature(fn).parameters
    result_dim = resolve_dim(signature.result) if signature.result in DIMENSIONS else None

    def call(*args: Any, **kwargs: Any) -> Quantity:
        if args:
            raise RuleError(name, f"{name}() takes keyword arguments only, e.g. {name}(k=1)")
        values: dict[str, float] = {}
        for key, q in kwargs.items():
            if key not in params:
                raise RuleError(
                    name,
                    f"{name}() has no argument '{key}'{did_you_mean(key, params)}; "
                    f"its arguments are {', '.join(params)}",
                )
            want = signature.args.get(key, "dimensionless")
            q = q if isinstance(q, Quantity) else Quantity(float(q))
            if want in DIMENSIONS and q.dim != DIMENSIONS[want]:
                raise RuleError(
                    name, f"{name}(): argument '{key}' must be {_a(want)}, found {_a(dim_name(q.dim))}"
                )
            values[key] = q.value
        for key, p in params.items():
            if key in values:
                continue
            if key in ctx.values:
                values[key] = ctx.values[key]
                ctx.used = True
            elif p.default is inspect.Parameter.empty and p.kind is not inspect.Parameter.VAR_KEYWORD:
                raise RuleError(name, f"{name}() needs '{key}': give it as {name}({key}=...)")
        out = fn(**values)
        if isinstance(out, Quantity):
            return out
        return Quantity(float(out), result_dim or (0, 0, 0, 0, 0))

    return call


class Quantities:
    """Evaluation of field values and parameter scopes (a part of the Elaborator)."""

    errors: ErrorCollector
    functions: dict[str, Callable[..., Quantity]]
    poisoned: dict[int, set[str]]

    # ---------------------------------------------------------------- quantities
    def quantity(
        self, raw: Raw, dim: str, env: dict[str, Quantity], chain: tuple[str, ...] = (), what: str = ""
    ) -> float | None:
        """Evaluate one field to a canonical float, or record an error and return None."""
        value = raw.value
        label = what or str(raw.path[-1])
        if self._depends_on_failed(value, env):
            return None
        try:
            if isinstance(value, bool):
                raise UnitError(f"'{label}' must be a {dim}, found a boolean", 0)
            if isinstance(value, int | float):
                q = parse_quantity(value)
                if dim != "dimensionless" and q.dim != DIMENSIONS[dim]:
                    raise UnitError(f"'{label}': the number {value} has no unit", 0)
            else:
                q = evaluate(str(value), env, self.functions)
            want = DIMENSIONS[dim]
            if q.dim != want:
                raise UnitError(f"'{label}' must be a {dim}, found a {dim_name(q.dim)} ({value!r})", 0)
            if not np.isfinite(q.value):
                raise UnitError(f"'{label}' is not finite ({value!r})", 0)
            return q.value
        except (ExprError, UnitError, RuleError) as exc:
            offset = getattr(exc, "offset", 0) or 0
            loc = raw.src.marks.text_loc(raw.path, offset) if isinstance(value, str) else raw.loc
            msg = _tidy(getattr(exc, "message", None) or str(exc))
            if label not in msg:
                msg = f"'{label}': {msg}"
            self.errors.add(loc, msg, _example(dim), chain)
            return None

    def _depends_on_failed(self, value: Any, env: dict[str, Quantity]) -> bool:
        """True if an expression uses a parameter whose own evaluation already failed (reported)."""
        bad = self.poisoned.get(id(env))
        return bool(bad) and bool(_free_names(value) & bad)

    # ---------------------------------------------------------------- params
    def param_env(
        self,
        params: dict[str, Any],
        src: Source,
        base_path: tuple,
        given: dict[str, Raw],
        given_env: dict[str, Quantity],
        chain: tuple[str, ...],
        where: Loc | None,
        template_name: str,
        shared: dict[str, Quantity] | None = None,
    ) -> dict[str, Quantity]:
        """Evaluate a template's (or file's) parameters: given values in the caller's scope,
        defaults in the template's own scope (in dependency order). ``shared`` holds parameters
        already evaluated elsewhere (a file's imported params): visible to the defaults, and
        replaced by a given value of the same name and dimension."""
        env: dict[str, Quantity] = dict(shared or {})
        bad = self.poisoned.setdefault(id(env), set())
        specs: dict[str, ParamSpec] = {}
        for name, spec in params.items():
            specs[name] = spec if isinstance(spec, ParamSpec) else ParamSpec(default=spec)
        for name, raw in given.items():
            if name in specs or name not in env:
                continue
            q = self._eval_param(raw, given_env, ParamSpec(default=None), name, chain)
            if q is not None and q.dim != env[name].dim:
                self.errors.add(
                    raw.loc,
                    f"parameter '{name}' must be a {dim_name(env[name].dim)} like its "
                    f"imported value {env[name]}, found a {dim_name(q.dim)}",
                    f"a {dim_name(env[name].dim)}",
                    chain,
                )
                q = None
            if q is not None:
                env[name] = q
            else:
                bad.add(name)
        for name in given:
            if name not in specs and name not in env:
                raw = given[name]
                self.errors.add(
                    raw.src.marks.loc(raw.path, key=True),
                    f"template '{template_name}' has no parameter '{name}'{did_you_mean(name, specs)}",
                    "one of: " + (", ".join(specs) or "(no parameters)"),
                    chain,
                )
        for name, raw in given.items():
            if name not in specs:
                continue
            q = self._eval_param(raw, given_env, specs[name], name, chain)
            if q is not None:
                env[name] = q
            else:
                bad.add(name)
        # defaults, possibly referring to other parameters of the same template
        todo = [n for n in specs if n not in env and n not in given]
        for _ in range(len(todo) + 1):
            progress = False
            for name in list(todo):
                spec = specs[name]
                path = base_path + (name,)
                if spec.default is None:
                    self.errors.add(
                        where,
                        f"template '{template_name}' needs a value for parameter '{name}'",
                        f"params: {{{name}: ...}}",
                        chain,
                    )
                    todo.remove(name)
                    bad.add(name)
                    continue
                dpath = path + ("default",) if isinstance(params[name], ParamSpec) else path
                raw = Raw(spec.default, src, dpath)
                deps = _free_names(spec.default)
                if any(d in todo and d != name for d in deps):
                    continue
                q = self._eval_param(raw, env, spec, name, chain)
                if q is not None:
                    env[name] = q
                else:
                    bad.add(name)
                todo.remove(name)
                progress = True
            if not todo or not progress:
                break
        bad.update(todo)
        for name in todo:
            self.errors.add(
                src.marks.loc(base_path + (name,)),
                f"parameter '{name}' depends on itself through other parameters",
                "no cycles",
                chain,
            )
        return env

    def _eval_param(
        self, raw: Raw, env: dict[str, Quantity], spec: ParamSpec, name: str, chain: tuple[str, ...]
    ) -> Quantity | None:
        if self._depends_on_failed(raw.value, env):
            return None
        try:
            value = raw.value
            if isinstance(value, bool):
                raise UnitError(f"parameter '{name}' must be a number or quantity, found a boolean")
            q = (
                parse_quantity(value)
                if isinstance(value, int | float)
                else evaluate(str(value), env, self.functions)
            )
            if spec.dim:
                want = resolve_dim(spec.dim)
            elif spec.default is not None and raw.value is not spec.default:
                want = None  # checked against the default's dimension below
            else:
                want = None
            if want is not None and q.dim != want:
                raise UnitError(f"parameter '{name}' must be a {spec.dim}, found a {dim_name(q.dim)}")
            if want is None and spec.default is not None and raw.value is not spec.default:
                dq = parse_quantity(spec.default) if isinstance(spec.default, int | float) else None
                # a default over names this scope lacks cannot be evaluated here (skipped before
                # the evaluator spends time on a suggestion no one reads)
                if dq is None and _free_names(spec.default) <= env.keys():
                    try:
                        dq = evaluate(str(spec.default), env, self.functions)
                    except (ExprError, UnitError, RuleError):
                        dq = None
                if dq is not None and dq.dim != q.dim:
                    raise _ParamError(
                        f"a {dim_name(dq.dim)} such as {spec.default!r}",
                        f"parameter '{name}' must be a {dim_name(dq.dim)} like its default "
                        f"{spec.default!r}, found a {dim_name(q.dim)}",
                    )
            for bound, op in ((spec.min, "min"), (spec.max, "max")):
                if bound is None:
                    continue
                b = parse_quantity(bound) if isinstance(bound, int | float) else evaluate(str(bound), {})
                if b.dim != q.dim:
                    raise UnitError(f"parameter '{name}': its {op} {bound!r} has another dimension")
                if (op == "min" and q.value < b.value) or (op == "max" and q.value > b.value):
                    lo = "" if spec.min is None else f"≥ {spec.min}"
                    hi = "" if spec.max is None else f"≤ {spec.max}"
                    self.errors.add(
                        raw.loc,
                        f"parameter '{name}' = {q} is out of range",
                        f"a value {' and '.join(x for x in (lo, hi) if x)}",
                        chain,
                    )
                    return None
            return q
        except (ExprError, UnitError, RuleError) as exc:
            offset = getattr(exc, "offset", 0) or 0
            loc = raw.src.marks.text_loc(raw.path, offset) if isinstance(raw.value, str) else raw.loc
            msg = _tidy(getattr(exc, "message", None) or str(exc))
            expected = getattr(exc, "expected", None) or (
                f"a {spec.dim}" if spec.dim else "a number or a quantity such as '20 mV'"
            )
            self.errors.add(loc, msg, expected, chain)
            return None


class _ParamError(UnitError):
    """A parameter error that knows what was expected."""

    def __init__(self, expected: str, message: str) -> None:
        super().__init__(message)
        self.expected = expected


def _a(dim: str) -> str:
    """'a voltage', 'an angle', but plain 'dimensionless'."""
    if dim == "dimensionless":
        return "dimensionless"
    return ("an " if dim[:1] in "aeiou" else "a ") + dim


def _free_names(value: Any) -> set[str]:
    """Names an expression uses (empty when it does not parse; evaluating it reports that)."""
    if not isinstance(value, str):
        return set()
    try:
        return names_in(value)
    except (ExprError, UnitError):
        return set()


def _tidy(msg: str) -> str:
    """Collapse 'rule(): rule: ...' from nested error wrapping."""
    return re.sub(r"\b(\w+)\(\): \1: ", r"\1: ", msg)


def _example(dim: str) -> str:
    ex = {
        "capacitance": "'5 nF'",
        "conductance": "'0.1 uS' or a rule such as 'transmission(k=1)'",
        "voltage": "'-60 mV'",
        "current": "'2 nA'",
        "time": "'20 ms'",
        "per_voltage": "'0.05 /mV'",
        "dimensionless": "a plain number",
        "rate": "'2 Hz'",
    }
    return f"a {dim} such as {ex.get(dim, 'a quantity with a unit')}"
