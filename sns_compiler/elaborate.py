"""Elaboration: instantiate templates, evaluate quantities and rules, flatten to a NetworkGraph.

Every quantity is evaluated by the safe evaluator (:mod:`sns_compiler.expr`) in the scope of the
template instance where it is written, unit-checked, and converted to canonical units. Errors are
collected and reported together, each at its file position, with the instantiation chain.
"""

from __future__ import annotations

import inspect
import io
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import fileio
from . import rules as rules_mod
from .errors import ErrorCollector, Loc, SNSError, did_you_mean
from .expr import ExprError, evaluate, names_in
from .fields import NAP, NAP_STATE, NEURON, SYNAPSE_KEYS, bound_problem, nap_dims
from .graph import NAP_FIELDS, NEURON_FIELDS, InputChannel, InstanceInfo, NetworkGraph, name_matcher
from .loader import Def, Loader, Source
from .models import Body, InstanceSpec, NeuronSpec, ParamSpec, PortSpec, SynapseSpec, Template
from .rules import RuleError
from .stimuli import (
    AMOUNT_EXPECTED,
    KEY_DIMS,
    REQUIRED_KEYS,
    SLOPE_EXPECTED,
    load_csv,
    stimulus_problem,
    to_current,
)
from .units import DIMENSIONS, Quantity, UnitError, dim_name, parse_quantity, resolve_dim
from .yamlio import Marks

# defaults and dimensions of every field, from the one table in sns_compiler.fields
NEURON_DEFAULTS = {f.name: f.default for f in NEURON.values() if f.default is not None}
NEURON_DIMS = {f.name: f.dim for f in NEURON.values()}
NAP_DIMS = nap_dims()
NAP_DEFAULTS = {
    **{f.name: f.default for f in NAP.values() if f.default is not None},
    **{f.relative: f.relative_default for f in NAP.values() if f.relative},
}
SYN_DIMS = SYNAPSE_KEYS
STIM_DIMS = KEY_DIMS
BUILTIN_NEURON = "nonspiking"
_CALL = re.compile(r"\b(?:" + "|".join(rules_mod.RULES) + r")\s*\(")


@dataclass
class Raw:
    """A raw field value and where it was written."""

    value: Any
    src: Source
    path: tuple

    @property
    def loc(self) -> Loc:
        return self.src.marks.loc(self.path)


@dataclass
class Frame:
    """One body being elaborated: the top level or a template instance."""

    prefix: str
    src: Source
    body: Body
    path: tuple  # YAML path of the body inside src
    env: dict[str, Quantity]
    chain: tuple[str, ...]
    local: dict[str, dict[str, Def]] = field(default_factory=dict)
    neurons: dict[str, tuple[int, int]] = field(default_factory=dict)  # local name -> (start, count)
    subs: dict[str, InstanceInfo] = field(default_factory=dict)
    info: InstanceInfo | None = None


@dataclass
class PendingSynapses:
    frame: Frame
    spec: SynapseSpec
    index: int
    pre: np.ndarray
    post: np.ndarray
    g_file: np.ndarray | None
    type_def: Def
    fields: dict[str, Raw]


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


class Elaborator:
    """Turns a loaded root Source into a NetworkGraph."""

    def __init__(self, loader: Loader, root: Source, overrides: dict[str, str] | None = None):
        self.loader = loader
        self.root = root
        self.overrides = dict(overrides or {})
        self.errors = ErrorCollector()
        self.rule_ctx = _RuleContext()
        self.functions = _rule_functions(self.rule_ctx)
        # neuron table (python lists while building)
        self.names: list[str] = []
        self.cols: dict[str, list[float]] = {f: [] for f in NEURON_FIELDS}
        self.napcols: dict[str, list[float]] = {f: [] for f in NAP_FIELDS}
        self.ntype: list[str] = []
        self.ninst: list[str] = []
        self.nloc: list[str] = []
        self.pending: list[PendingSynapses] = []
        self.instances: dict[str, InstanceInfo] = {}
        self.file_envs: dict[Path, dict[str, Quantity]] = {}
        self.poisoned: dict[int, set[str]] = {}
        self._template_stack: list[int] = []
        self.n_synapses = 0
        self.n_instances = 0
        self._sizes: dict[int, tuple[int, int]] = {}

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
                if dq is None:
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

    def file_env(self, src: Source) -> dict[str, Quantity]:
        if src.path in self.file_envs:
            return self.file_envs[src.path]
        given: dict[str, Raw] = {}
        if src is self.root and self.overrides:
            # --param values are reported at the command line, column = offset in NAME=VALUE
            marks = Marks("--param")
            cli = Source(Path("--param"), "--param", src.model, marks, "")
            for k, v in self.overrides.items():
                marks.values[("params", k)] = (1, len(k) + 2)
                marks.keys[("params", k)] = (1, 1)
                given[k] = Raw(v, cli, ("params", k))
        shared: dict[str, Quantity] = {}
        origin: dict[str, Source] = {}
        scope = src.scope
        for child, ipath in scope.param_sources if scope is not None else ():
            for name, q in self.file_env(child).items():
                if name in src.model.params:
                    self.errors.add(
                        src.loc(("params", name), key=True),
                        f"parameter '{name}' is also imported from {child.display}",
                        "distinct names",
                        (f"imported at {src.loc(ipath)}",),
                    )
                elif name in shared and (shared[name].value != q.value or shared[name].dim != q.dim):
                    self.errors.add(
                        src.loc(ipath),
                        f"parameter '{name}' is imported with two values "
                        f"({origin[name].display}: {shared[name]}, {child.display}: {q})",
                        "one value per name",
                    )
                else:
                    shared[name], origin[name] = q, child
        env = self.param_env(
            src.model.params, src, ("params",), given, {}, (), src.loc(()), src.display, shared
        )
        self.file_envs[src.path] = env
        return env

    # ---------------------------------------------------------------- lookup
    def lookup(self, frame: Frame, kind: str, name: str, raw: Raw) -> Def | None:
        if name in frame.local.get(kind, {}):
            return frame.local[kind][name]
        assert frame.src.scope is not None
        d = frame.src.scope.lookup(kind, name)
        if d is None:
            known = set(frame.local.get(kind, {})) | set(frame.src.scope.names(kind))
            if kind == "neuron_types":
                known.add(BUILTIN_NEURON)
            label = {"neuron_types": "neuron type", "synapse_types": "synapse type", "templates": "template"}[
                kind
            ]
            self.errors.add(
                raw.loc,
                f"unknown {label} '{name}'{did_you_mean(name, known)}",
                f"a {label} defined in this file or an imported one"
                + (f" (known: {', '.join(sorted(known))})" if 0 < len(known) <= 12 else ""),
                frame.chain,
            )
        return d

    def _type_fields(self, frame: Frame, kind: str, name: str, raw: Raw) -> tuple[dict[str, Raw], Def | None]:
        """Merged fields of a type and its ``extends`` chain (child wins), with their positions."""
        fields: dict[str, Raw] = {}
        chain: list[Def] = []
        current_name, current_raw, current_frame = name, raw, frame
        first: Def | None = None
        seen: set[int] = set()
        while True:
            if (
                kind == "neuron_types"
                and current_name == BUILTIN_NEURON
                and self._lookup_quiet(current_frame, kind, current_name) is None
            ):
                break
            d = self.lookup(current_frame, kind, current_name, current_raw)
            if d is None:
                return fields, None
            if id(d) in seen:
                self.errors.add(
                    d.loc,
                    f"type '{current_name}' extends itself",
                    "an 'extends' chain without cycles",
                    frame.chain,
                )
                return fields, None
            seen.add(id(d))
            first = first or d
            chain.append(d)
            if d.model.extends is None:
                break
            current_raw = Raw(d.model.extends, d.src, d.path + ("extends",))
            current_name = d.model.extends
            current_frame = Frame(
                frame.prefix,
                d.src,
                frame.body,
                frame.path,
                frame.env,
                frame.chain,
                local={} if d.src is not frame.src else frame.local,
            )
        for d in reversed(chain):
            for fname, value in d.model:
                if fname in ("extends", "doc") or value is None:
                    continue
                if fname == "nap":
                    for nf, nv in value:
                        if nv is not None and nf in d.model.nap.model_fields_set | {"G_Na"}:
                            fields[f"nap.{nf}"] = Raw(nv, d.src, d.path + ("nap", nf))
                    fields.setdefault("nap", Raw(True, d.src, d.path + ("nap",)))
                    continue
                if fname in d.model.model_fields_set:
                    fields[fname] = Raw(value, d.src, d.path + (fname,))
        return fields, first

    def _lookup_quiet(self, frame: Frame, kind: str, name: str) -> Def | None:
        if name in frame.local.get(kind, {}):
            return frame.local[kind][name]
        assert frame.src.scope is not None
        return frame.src.scope.lookup(kind, name)

    def _env_for(self, d: Def | None, frame: Frame) -> dict[str, Quantity]:
        """Types defined in a template body see its parameters; file-level ones their file's."""
        if d is None or (d.src is frame.src and d.path[: len(frame.path)] == frame.path and frame.path):
            return frame.env
        return self.file_env(d.src)

    # ---------------------------------------------------------------- bodies
    def run(self) -> NetworkGraph:
        src = self.root
        assert src.scope is not None
        neurons, instances = self._body_size(src.model, src.scope, ())
        for name, value in (("neurons", neurons), ("instances", instances)):
            if value > fileio.limit(name):
                raise fileio.limit_error(src.loc(()), name, f"the network's {value:,} {name}")
        env = self.file_env(src)
        frame = Frame("", src, src.model, (), env, ())
        self.body(frame)
        graph = self.finish(frame)
        self.errors.raise_if_any()
        return graph

    def body(self, frame: Frame) -> None:
        body = frame.body
        frame.local = {"neuron_types": {}, "synapse_types": {}, "templates": {}}
        if frame.path:  # template-local types
            for kind in ("neuron_types", "synapse_types"):
                for name, model in getattr(body, kind).items():
                    frame.local[kind][name] = Def(kind, name, model, frame.src, frame.path + (kind, name))
        for name, spec in body.neurons.items():
            self.neuron(frame, name, spec)
        for name, spec in body.instances.items():
            self.instance(frame, name, spec)
        for i, spec in enumerate(body.synapses):
            self.synapse_statement(frame, i, spec)

    def neuron(self, frame: Frame, name: str, spec: NeuronSpec) -> None:
        path = frame.path + ("neurons", name)
        tname = spec.type or BUILTIN_NEURON
        traw = Raw(tname, frame.src, path + ("type",) if spec.type else path)
        fields, tdef = self._type_fields(frame, "neuron_types", tname, traw)
        if tdef is None and not (
            tname == BUILTIN_NEURON and self._lookup_quiet(frame, "neuron_types", tname) is None
        ):
            return
        type_env = self._env_for(tdef, frame)
        envs: dict[str, dict[str, Quantity]] = {k: type_env for k in fields}
        for fname in spec.model_fields_set:
            value = getattr(spec, fname)
            if fname in ("type", "count", "doc") or value is None:
                continue
            if fname == "nap":
                for nf in value.model_fields_set | {"G_Na"}:
                    fields[f"nap.{nf}"] = Raw(getattr(value, nf), frame.src, path + ("nap", nf))
                    envs[f"nap.{nf}"] = frame.env
                fields["nap"] = Raw(True, frame.src, path + ("nap",))
                continue
            fields[fname] = Raw(value, frame.src, path + (fname,))
            envs[fname] = frame.env
        chain = frame.chain
        vals: dict[str, float | None] = {}
        for f in ("C", "G_m", "E_r", "I_bias", "R"):
            raw = fields.get(f) or Raw(NEURON_DEFAULTS[f], frame.src, path)
            vals[f] = self.quantity(raw, NEURON_DIMS[f], envs.get(f, type_env), chain, f)
        if "V0" in fields:
            vals["V0"] = self.quantity(fields["V0"], "voltage", envs["V0"], chain, "V0")
        else:
            vals["V0"] = vals["E_r"]
        loc = frame.src.loc(path, key=True)
        ok = all(v is not None for v in vals.values())
        if ok:
            for f, decl in NEURON.items():
                problem = bound_problem(decl, vals[f])  # type: ignore[arg-type]
                if problem:
                    raw = fields.get(f) or Raw(None, frame.src, path)
                    self.errors.add(raw.loc, problem, decl.expected)
                    ok = False
        nap = self._nap(fields, envs, type_env, vals, chain, path, frame) if "nap" in fields else None
        if nap is False:
            ok = False
        for f, decl in NAP_STATE.items():
            if f not in fields:
                continue
            if "nap" not in fields:
                self.errors.add(
                    fields[f].loc,
                    f"'{f}' is an initial NaP gate state, but this neuron has no NaP channel",
                    f"a 'nap' entry on the neuron or its type, or no '{f}'",
                    chain,
                )
                ok = False
                continue
            v = self.quantity(fields[f], decl.dim, envs[f], chain, f)
            problem = None if v is None else bound_problem(decl, v)
            if problem:
                self.errors.add(fields[f].loc, problem, decl.expected, chain)
            if v is None or problem:
                ok = False
            elif nap:
                nap[f] = v
        if not ok:
            return
        count = spec.count
        full = frame.prefix + name
        start = len(self.names)
        n = 1 if count is None else count
        if start + n > fileio.limit("neurons"):
            err = fileio.limit_error(loc, "neurons", f"{start + n:,} neurons")
            raise err.with_note(chain[-1]) if chain else err
        names = [full] if count is None else [f"{full}[{i}]" for i in range(n)]
        self.names.extend(names)
        for f in NEURON_FIELDS:
            self.cols[f].extend([float(vals[f])] * n)  # type: ignore[arg-type]
        for f in NAP_FIELDS:
            self.napcols[f].extend([float(nap.get(f, np.nan)) if nap else np.nan] * n)
        self.ntype.extend([tname] * n)
        inst = frame.prefix[:-1] if frame.prefix else ""
        self.ninst.extend([inst] * n)
        self.nloc.extend([str(loc)] * n)
        frame.neurons[name] = (start, n if count is not None else 0)

    def _nap(
        self,
        fields: dict[str, Raw],
        envs: dict[str, dict[str, Quantity]],
        env: dict[str, Quantity],
        vals: dict[str, float | None],
        chain: tuple[str, ...],
        path: tuple,
        frame: Frame,
    ) -> dict[str, float] | bool:
        out: dict[str, float] = {}
        E_r = vals["E_r"]
        if E_r is None:
            return False
        ok = True

        def get(key: str, dim: str, default: Any = None) -> float | None:
            raw = fields.get(f"nap.{key}")
            if raw is None:
                if default is None:
                    return None
                raw = Raw(default, frame.src, path + ("nap",))
            return self.quantity(raw, dim, envs.get(f"nap.{key}", env), chain, key)

        for absn, reln in (("E_Na", "dE_Na"), ("E_m", "dE_m"), ("E_h", "dE_h")):
            if f"nap.{absn}" in fields and f"nap.{reln}" in fields:
                self.errors.add(
                    fields[f"nap.{reln}"].loc,
                    f"give either '{absn}' or '{reln}', not both",
                    f"'{absn}' (absolute) or '{reln}' (relative to rest)",
                )
                ok = False
                out[absn] = np.nan
                continue
            if f"nap.{absn}" in fields:
                v = get(absn, "voltage")
                out[absn] = v if v is not None else np.nan
            else:
                v = get(reln, "voltage", NAP_DEFAULTS[reln])
                out[absn] = E_r + v if v is not None else np.nan
        plain = [f for f in NAP.values() if f.default is not None]  # S_m, K_m, S_h, K_h, tau_h_max, tau_m
        for decl in plain:
            v = get(decl.name, decl.dim, decl.default)
            out[decl.name] = v if v is not None else np.nan
        if any(np.isnan(v) for v in out.values()):
            return False
        for decl in sorted(plain, key=lambda d: d.name != "tau_h_max"):  # tau_h_max reported first
            problem = bound_problem(decl, out[decl.name])
            if problem:
                self.errors.add(
                    fields.get(f"nap.{decl.name}", Raw(0, frame.src, path)).loc, problem, decl.expected
                )
                ok = False
        # the rule context: a neuron's own parameters, relative to its rest
        self.rule_ctx.values = {
            "G_m": vals["G_m"],
            "R": vals["R"],
            "C": vals["C"],
            "S_m": out["S_m"],
            "E_m": out["E_m"] - E_r,
            "K_m": out["K_m"],
            "S_h": out["S_h"],
            "E_h": out["E_h"] - E_r,
            "K_h": out["K_h"],
            "dE_Na": out["E_Na"] - E_r,
            "tau_h_max": out["tau_h_max"],
        }
        g = get("G_Na", "conductance")
        self.rule_ctx.values = {}
        if g is None:
            return False
        problem = bound_problem(NAP["G_Na"], g)
        if problem:
            self.errors.add(fields["nap.G_Na"].loc, problem, NAP["G_Na"].expected)
            ok = False
        out["G_Na"] = g
        return out if ok else False

    def instance(self, frame: Frame, name: str, spec: InstanceSpec) -> None:
        path = frame.path + ("instances", name)
        raw = Raw(spec.template, frame.src, path + ("template",))
        tdef = self.lookup(frame, "templates", spec.template, raw)
        if tdef is None:
            return
        template: Template = tdef.model
        full = frame.prefix + name
        loc = frame.src.loc(path, key=True)
        if id(tdef) in self._template_stack:
            self.errors.add(
                frame.src.loc(path + ("template",)),
                f"template '{spec.template}' instantiates itself (through '{full}')",
                "a template hierarchy without cycles",
                frame.chain,
            )
            return
        note = f"in instance '{full}' of template '{spec.template}' at {loc}"
        chain = frame.chain + (note,)
        self.n_instances += 1
        # the whole subtree's size is known from the definitions: refuse a template that would
        # expand beyond the limits before building any of it (a self-doubling template is 2^depth)
        sub_neurons, sub_instances = self._template_size(tdef, ())
        if self.n_instances + sub_instances > fileio.limit("instances"):
            raise fileio.limit_error(
                loc,
                "instances",
                f"instance '{full}' of '{spec.template}' expanding to {sub_instances + 1:,} instances",
            ).with_note(note)
        if len(self.names) + sub_neurons > fileio.limit("neurons"):
            raise fileio.limit_error(
                loc, "neurons", f"instance '{full}' of '{spec.template}' expanding to {sub_neurons:,} neurons"
            ).with_note(note)
        if len(self._template_stack) >= fileio.limit("template_depth"):
            raise fileio.limit_error(
                loc, "template_depth", f"template nesting {len(self._template_stack) + 1} levels deep"
            ).with_note(note)
        given = {k: Raw(v, frame.src, path + ("params", k)) for k, v in spec.params.items()}
        env = self.param_env(
            template.params, tdef.src, tdef.path + ("params",), given, frame.env, chain, loc, spec.template
        )
        info = InstanceInfo(
            full, spec.template, str(loc), {k: str(v) for k, v in env.items()}, first=len(self.names)
        )
        sub = Frame(full + ".", tdef.src, template, tdef.path, env, chain, info=info)
        self._template_stack.append(id(tdef))
        try:
            self.body(sub)
        finally:
            self._template_stack.pop()
        info.stop = len(self.names)
        # ports
        for pname, pspec in template.ports.items():
            ps = pspec if isinstance(pspec, PortSpec) else PortSpec(neuron=pspec)
            ppath = tdef.path + ("ports", pname) + (("neuron",) if isinstance(pspec, PortSpec) else ())
            idx = self.resolve_ref(sub, ps.neuron, Raw(ps.neuron, tdef.src, ppath), want=None)
            if idx is not None:
                info.ports[pname] = (ps.dir, list(idx))
        self.instances[full] = info
        frame.subs[name] = info

    # ---------------------------------------------------------------- references
    def resolve_ref(self, frame: Frame, ref: str, raw: Raw, want: str | None) -> np.ndarray | None:
        """Neuron indices for 'name', 'group', 'group[3]', 'inst.port' or 'inst.sub.port'."""
        m = re.fullmatch(r"\s*([A-Za-z_][\w.]*)\s*(?:\[\s*(\d+)\s*(?::\s*(\d+)\s*)?\])?\s*", ref)
        if not m:
            self.errors.add(
                raw.loc,
                f"'{ref}' is not a neuron reference",
                "'neuron', 'group[i]' or 'instance.port'",
                frame.chain,
            )
            return None
        dotted, i0, i1 = m.group(1), m.group(2), m.group(3)
        parts = dotted.split(".")
        idx: np.ndarray | None = None
        if len(parts) == 1:
            if parts[0] in frame.neurons:
                start, count = frame.neurons[parts[0]]
                idx = np.arange(start, start + max(count, 1), dtype=np.int64)
            else:
                choices = list(frame.neurons) + [
                    f"{s}.{p}" for s, inf in frame.subs.items() for p in inf.ports
                ]
                hint = did_you_mean(parts[0], choices)
                if parts[0] in frame.subs:
                    ports = ", ".join(f"{parts[0]}.{p}" for p in frame.subs[parts[0]].ports) or "none"
                    msg = f"'{ref}' is an instance, not a neuron; connect to one of its ports ({ports})"
                else:
                    msg = f"unknown neuron '{ref}'{hint}"
                self.errors.add(
                    raw.loc, msg, "a neuron, group or instance.port defined in this body", frame.chain
                )
                return None
        else:
            info = frame.subs.get(parts[0])
            if info is None:
                self.errors.add(
                    raw.loc,
                    f"unknown instance '{parts[0]}' in '{ref}'{did_you_mean(parts[0], frame.subs)}",
                    "an instance defined in this body",
                    frame.chain,
                )
                return None
            for depth, part in enumerate(parts[1:], start=1):
                last = depth == len(parts) - 1
                if last:
                    if part not in info.ports:
                        ports = ", ".join(info.ports) or "none"
                        self.errors.add(
                            raw.loc,
                            f"instance '{info.path}' (template '{info.template}') has no port "
                            f"'{part}'{did_you_mean(part, info.ports)}",
                            f"one of its ports: {ports}",
                            frame.chain,
                        )
                        return None
                    pdir, lst = info.ports[part]
                    if want and pdir not in (want, "inout"):
                        self.errors.add(
                            raw.loc,
                            f"port '{ref}' is an {pdir}put port, used as an {want}put",
                            f"an '{want}' or 'inout' port",
                            frame.chain,
                        )
                        return None
                    idx = np.asarray(lst, dtype=np.int64)
                else:
                    child = self.instances.get(f"{info.path}.{part}")
                    if child is None:
                        self.errors.add(
                            raw.loc,
                            f"instance '{info.path}' has no sub-instance '{part}'",
                            "instance.sub.port",
                            frame.chain,
                        )
                        return None
                    info = child
        assert idx is not None
        if i0 is not None:
            a = int(i0)
            b = int(i1) if i1 is not None else a + 1
            if not (0 <= a < b <= len(idx)):
                self.errors.add(
                    raw.loc,
                    f"index [{i0}{':' + i1 if i1 else ''}] is out of range for '{dotted}' "
                    f"({len(idx)} neurons)",
                    f"indices 0..{len(idx) - 1}",
                    frame.chain,
                )
                return None
            idx = idx[a:b]
        return idx

    # ---------------------------------------------------------------- synapses
    def synapse_statement(self, frame: Frame, i: int, spec: SynapseSpec) -> None:
        path = frame.path + ("synapses", i)
        pre = self.resolve_ref(frame, spec.from_, Raw(spec.from_, frame.src, path + ("from",)), "out")
        post = self.resolve_ref(frame, spec.to, Raw(spec.to, frame.src, path + ("to",)), "in")
        traw = Raw(spec.type, frame.src, path + ("type",))
        fields, tdef = self._type_fields(frame, "synapse_types", spec.type, traw)
        if pre is None or post is None or tdef is None:
            return
        for fname in spec.model_fields_set:
            if fname in SYN_DIMS and getattr(spec, fname) is not None:
                fields[fname] = Raw(getattr(spec, fname), frame.src, path + (fname,))
        pairs = self.pattern(frame, spec, path, pre, post)
        if pairs is None:
            return
        a, b, gfile = pairs
        self.pending.append(PendingSynapses(frame, spec, i, a, b, gfile, tdef, fields))

    def pattern(
        self, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
        p = spec.pattern
        loc = frame.src.loc(path + ("pattern",)) if p is not None else frame.src.loc(path)
        kind = p if isinstance(p, str) else None
        if p is not None and not isinstance(p, str):
            set_keys = [
                k
                for k in ("one_to_one", "all_to_all", "pairs", "random", "file")
                if getattr(p, k) is not None
            ]
            if len(set_keys) != 1:
                self.errors.add(
                    loc,
                    f"a pattern needs exactly one kind, found "
                    f"{len(set_keys)} ({', '.join(set_keys) or 'none'})",
                    "one of one_to_one, all_to_all, pairs, random, file",
                    frame.chain,
                )
                return None
            kind = set_keys[0]
        npre, npost = len(pre), len(post)
        if kind is None:
            if npre == 1 or npost == 1 or npre == npost == 1:
                kind = "all_to_all"
            else:
                self.errors.add(
                    frame.src.loc(path),
                    f"'{spec.from_}' ({npre} neurons) to '{spec.to}' ({npost} neurons) "
                    "needs a connection pattern",
                    "pattern: one_to_one, all_to_all, pairs, random or file",
                    frame.chain,
                )
                return None
        if kind == "one_to_one":
            self._count_synapses(frame, loc, npre)
            if npre != npost:
                self.errors.add(
                    loc,
                    f"one_to_one needs groups of equal size, found {npre} and {npost}",
                    "equal sizes",
                    frame.chain,
                )
                return None
            return pre, post, None
        if kind == "all_to_all":
            self._count_synapses(frame, loc, npre * npost, f"all_to_all between {npre} and {npost} neurons")
            return np.repeat(pre, npost), np.tile(post, npre), None
        assert p is not None and not isinstance(p, str)
        if kind == "pairs":
            big = [
                k for k, (i, j) in enumerate(p.pairs) if not (-(2**62) < i < 2**62 and -(2**62) < j < 2**62)
            ]
            if big:
                self.errors.add(
                    frame.src.loc(path + ("pattern", "pairs", big[0])),
                    f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
                    f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
                    frame.chain,
                )
                return None
            self._count_synapses(frame, loc, len(p.pairs))
            arr = np.asarray(p.pairs, dtype=np.int64).reshape(-1, 2)
            return self._pairs(frame, loc, arr, pre, post, None)
        if kind == "random":
            r = p.random
            assert r is not None
            rng = np.random.Generator(np.random.PCG64(r.seed))
            same = np.array_equal(pre, post)
            if (r.fan_in is None) == (r.p is None):
                self.errors.add(
                    loc,
                    "random needs exactly one of 'fan_in' or 'p'",
                    "random: {fan_in: 10, seed: 1}",
                    frame.chain,
                )
                return None
            a_list, b_list = [], []
            if r.fan_in is not None:
                self._count_synapses(
                    frame, loc, npost * r.fan_in, f"random fan_in {r.fan_in} into {npost} neurons"
                )
            else:
                self._count_synapses(
                    frame,
                    loc,
                    int(npre * npost * r.p),
                    f"random p = {r.p} between {npre} and {npost} neurons",
                )
                if npre * npost > 4 * fileio.limit("synapses"):
                    raise fileio.limit_error(
                        loc,
                        "synapses",
                        f"drawing random p between {npre} and {npost} neurons ({npre * npost:,} pairs)",
                    )
            if r.fan_in is not None:
                avail = npre - (1 if same and not r.allow_self else 0)
                if r.fan_in > avail:
                    self.errors.add(
                        frame.src.loc(path + ("pattern", "random", "fan_in")),
                        f"fan_in {r.fan_in} exceeds the {avail} available presynaptic neurons",
                        f"fan_in ≤ {avail}",
                        frame.chain,
                    )
                    return None
                for j in range(npost):
                    if same and not r.allow_self:
                        choice = rng.choice(npre - 1, size=r.fan_in, replace=False)
                        choice = np.where(choice >= j, choice + 1, choice)
                    else:
                        choice = rng.choice(npre, size=r.fan_in, replace=False)
                    choice.sort()
                    a_list.append(pre[choice])
                    b_list.append(np.full(r.fan_in, post[j]))
            else:
                for j in range(npost):
                    mask = rng.random(npre) < r.p
                    if same and not r.allow_self:
                        mask[j] = False
                    a_list.append(pre[mask])
                    b_list.append(np.full(int(mask.sum()), post[j]))
            if not a_list:
                return np.zeros(0, np.int64), np.zeros(0, np.int64), None
            return np.concatenate(a_list), np.concatenate(b_list).astype(np.int64), None
        if kind == "file":
            floc = frame.src.loc(path + ("pattern", "file"))
            try:
                fpath = fileio.resolve_input(
                    frame.src.path.parent,
                    str(p.file),
                    floc,
                    self.loader.roots,
                    "connection file",
                    "a .npy or .csv file relative to this file",
                )
                data = fileio.read_input_bytes(fpath, floc, f"connection file '{p.file}'")
            except SNSError as exc:
                self.errors.extend(exc.with_note(frame.chain[-1]) if frame.chain else exc)
                return None
            try:
                if fpath.suffix == ".npy":
                    if data[:2] == b"PK":  # a .npz archive named .npy
                        raise ValueError("an archive, not an array")
                    arr = fileio.npy_from_bytes(data)
                else:
                    arr = np.loadtxt(io.StringIO(data.decode("utf-8")), delimiter=",", ndmin=2, comments="#")
            except (ValueError, OSError, EOFError, UnicodeDecodeError) as exc:
                reason = type(exc).__name__ if fpath.suffix != ".npy" else str(exc)[:120]
                self.errors.add(
                    floc,
                    f"cannot read connection file '{p.file}' ({reason})",
                    "rows of pre, post[, g_max in µS]",
                    frame.chain,
                )
                return None
            if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "iuf":
                self.errors.add(
                    floc,
                    f"connection file '{p.file}' does not hold numbers"
                    + (f" (dtype {arr.dtype})" if isinstance(arr, np.ndarray) else " (an archive)"),
                    "an integer or float array of pre, post[, g_max in µS]",
                    frame.chain,
                )
                return None
            if arr.ndim != 2 or arr.shape[1] not in (2, 3):
                self.errors.add(
                    floc,
                    f"connection file '{p.file}' has shape {arr.shape}",
                    "an (n, 2) or (n, 3) array",
                    frame.chain,
                )
                return None
            g = arr[:, 2].astype(np.float64) if arr.shape[1] == 3 else None
            ij = arr[:, :2]
            if ij.dtype.kind == "f" and np.all(np.isfinite(ij)) and np.any(np.abs(ij) >= 2**62):
                self.errors.add(
                    floc,
                    f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
                    f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
                    frame.chain,
                )
                return None
            if ij.dtype.kind == "f" and not np.all(np.equal(np.mod(ij, 1), 0)):
                self.errors.add(
                    floc,
                    "connection indices must be integers",
                    "integer pre and post indices",
                    frame.chain,
                )
                return None
            self._count_synapses(frame, floc, len(ij))
            return self._pairs(frame, floc, ij.astype(np.int64), pre, post, g)
        return None

    def _template_size(self, tdef: Def, stack: tuple[int, ...]) -> tuple[int, int]:
        """(neurons, instances) that one instance of ``tdef`` creates below itself (memoised)."""
        key = id(tdef)
        if key in self._sizes:
            return self._sizes[key]
        if key in stack or len(stack) > fileio.limit("template_depth"):
            return 0, 0  # a cycle or too deep: reported when instantiated
        assert tdef.src.scope is not None
        size = self._body_size(tdef.model, tdef.src.scope, stack + (key,))
        self._sizes[key] = size
        return size

    def _body_size(self, body: Body, scope: Any, stack: tuple[int, ...]) -> tuple[int, int]:
        neurons = sum(1 if n.count is None else n.count for n in body.neurons.values())
        instances = 0
        for spec in body.instances.values():
            sub = scope.lookup("templates", spec.template)
            if sub is None:
                continue
            n, i = self._template_size(sub, stack)
            neurons += n
            instances += 1 + i
        return neurons, instances

    def _count_synapses(self, frame: Frame, loc: Loc, n: int, what: str = "") -> None:
        """Count a statement's synapses before they are built; past the limit, stop at once."""
        self.n_synapses += n
        if self.n_synapses > fileio.limit("synapses"):
            found = f"{what} ({n:,} synapses)" if what else f"{self.n_synapses:,} synapses"
            err = fileio.limit_error(loc, "synapses", found)
            raise err.with_note(frame.chain[-1]) if frame.chain else err

    def _pairs(
        self, frame: Frame, loc: Loc, arr: np.ndarray, pre: np.ndarray, post: np.ndarray, g: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
        if arr.size and (
            arr[:, 0].min() < 0
            or arr[:, 0].max() >= len(pre)
            or arr[:, 1].min() < 0
            or arr[:, 1].max() >= len(post)
        ):
            self.errors.add(
                loc,
                f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
                f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
                frame.chain,
            )
            return None
        return pre[arr[:, 0]], post[arr[:, 1]], g

    def resolve_synapses(
        self, cols: dict[str, np.ndarray], nap: dict[str, np.ndarray]
    ) -> tuple[list[np.ndarray], list[str], list[str], list[int]]:
        """Evaluate every pending synapse statement against the finished neuron table."""
        out_cols: dict[str, list[np.ndarray]] = {
            k: [] for k in ("pre", "post", "g_max", "E_syn", "E_lo", "E_hi", "type", "stmt")
        }
        type_names: list[str] = []
        tix: dict[str, int] = {}
        stmt_locs: list[str] = []
        E_r, R = cols["E_r"], cols["R"]
        for k, ps in enumerate(self.pending):
            frame, f = ps.frame, ps.fields
            env = self._env_for(ps.type_def, frame)
            chain = frame.chain
            a, b = ps.pre, ps.post
            n = len(a)
            stmt_loc = frame.src.loc(frame.path + ("synapses", ps.index))
            stmt_locs.append(str(stmt_loc))
            qname = (
                (frame.prefix + ps.spec.type)
                if ps.type_def.src is frame.src
                and frame.path
                and ps.type_def.path[: len(frame.path)] == frame.path
                else ps.spec.type
            )
            if qname not in tix:
                tix[qname] = len(type_names)
                type_names.append(qname)

            def val(
                key: str,
                raw_env: dict[str, Quantity] = env,
                f: dict = f,
                frame: Frame = frame,
                chain: tuple = chain,
            ) -> float | None:
                raw = f[key]
                e = (
                    frame.env
                    if raw.src is frame.src and raw.path[: len(frame.path) + 1] == frame.path + ("synapses",)
                    else raw_env
                )
                return self.quantity(raw, SYN_DIMS[key], e, chain, key)

            ok = True
            for absn, reln in (("E_syn", "dE"),):
                if absn in f and reln in f:
                    self.errors.add(
                        f[reln].loc,
                        f"give either '{absn}' or '{reln}', not both",
                        f"'{absn}' (absolute) or '{reln}' (relative to the postsynaptic rest)",
                    )
                    ok = False
            if "E_syn" not in f and "dE" not in f:
                self.errors.add(
                    stmt_loc,
                    "synapse has no reversal potential",
                    "'E_syn' or 'dE' in the synapse type",
                    chain,
                )
                ok = False
            if not ok:
                continue
            if "E_syn" in f:
                v = val("E_syn")
                if v is None:
                    continue
                E_syn = np.full(n, v)
            else:
                v = val("dE")
                if v is None:
                    continue
                E_syn = E_r[b] + v
            if ("E_lo" in f or "E_hi" in f) and ("lo" in f or "R" in f):
                self.errors.add(
                    f.get("lo", f.get("R")).loc,
                    "thresholds are given both absolute and relative",
                    "either E_lo and E_hi, or lo and R",
                )
                continue
            if "E_lo" in f or "E_hi" in f:
                if "E_lo" not in f or "E_hi" not in f:
                    self.errors.add(
                        (f.get("E_lo") or f.get("E_hi")).loc,
                        "give both 'E_lo' and 'E_hi'",
                        "absolute thresholds in pairs",
                    )
                    continue
                lo_v, hi_v = val("E_lo"), val("E_hi")
                if lo_v is None or hi_v is None:
                    continue
                E_lo, E_hi = np.full(n, lo_v), np.full(n, hi_v)
                if hi_v <= lo_v:
                    self.errors.add(
                        f["E_hi"].loc,
                        f"E_hi ({hi_v:g} mV) must be above E_lo ({lo_v:g} mV)",
                        "E_hi > E_lo",
                        chain,
                    )
                    continue
            else:
                lo_v = val("lo") if "lo" in f else 0.0
                r_v = val("R") if "R" in f else None
                if lo_v is None or ("R" in f and r_v is None):
                    continue
                E_lo = E_r[a] + lo_v
                E_hi = E_lo + (r_v if r_v is not None else R[a])
                if r_v is not None and r_v <= 0:
                    self.errors.add(
                        f["R"].loc,
                        f"'R' must be > 0, found {r_v:g} mV",
                        "a positive range such as '20 mV'",
                        chain,
                    )
                    continue
            if "g_max" not in f and ps.g_file is None:
                self.errors.add(
                    stmt_loc,
                    "synapse has no 'g_max'",
                    "g_max in the synapse type or the statement",
                    chain,
                )
                continue
            if ps.g_file is not None and "g_max" not in ps.spec.model_fields_set:
                g = ps.g_file.astype(np.float64)
            else:
                g = self._g_max(f["g_max"], env, frame, a, b, E_syn, E_lo, E_hi, cols, nap)
                if g is None:
                    continue
            if np.any(g < 0):
                self.errors.add(
                    f["g_max"].loc if "g_max" in f else stmt_loc,
                    f"g_max must be ≥ 0, found {g.min():g} µS",
                    "a non-negative conductance",
                    chain,
                )
                continue
            out_cols["pre"].append(a)
            out_cols["post"].append(b)
            out_cols["g_max"].append(g)
            out_cols["E_syn"].append(np.asarray(E_syn, dtype=np.float64))
            out_cols["E_lo"].append(np.asarray(E_lo, dtype=np.float64))
            out_cols["E_hi"].append(np.asarray(E_hi, dtype=np.float64))
            out_cols["type"].append(np.full(n, tix[qname], dtype=np.int32))
            out_cols["stmt"].append(np.full(n, k, dtype=np.int32))
        arrays = [
            np.concatenate(out_cols[c])
            if out_cols[c]
            else np.zeros(
                0,
                dtype=np.int64
                if c in ("pre", "post")
                else (np.int32 if c in ("type", "stmt") else np.float64),
            )
            for c in out_cols
        ]
        return arrays, type_names, stmt_locs, []

    def _g_max(
        self,
        raw: Raw,
        env: dict[str, Quantity],
        frame: Frame,
        a: np.ndarray,
        b: np.ndarray,
        E_syn: np.ndarray,
        E_lo: np.ndarray,
        E_hi: np.ndarray,
        cols: dict[str, np.ndarray],
        nap: dict[str, np.ndarray],
    ) -> np.ndarray | None:
        e = (
            frame.env
            if raw.src is frame.src and "synapses" in raw.path[len(frame.path) : len(frame.path) + 1]
            else env
        )
        text = raw.value
        uses_rule = isinstance(text, str) and bool(_CALL.findall(text))
        n = len(a)
        if not uses_rule or n == 0:
            v = self.quantity(raw, "conductance", e, frame.chain, "g_max")
            return None if v is None else np.full(n, v)
        E_rp = cols["E_r"][b]
        has = ~np.isnan(nap["G_Na"][b])
        ctx = np.column_stack(
            [
                E_hi - E_lo,
                E_syn - E_rp,
                cols["G_m"][b],
                cols["C"][b],
                cols["I_bias"][b],
                has.astype(float),
                np.where(has, nap["G_Na"][b], 0),
                np.where(has, nap["S_m"][b], 0),
                np.where(has, nap["E_m"][b] - E_rp, 0),
                np.where(has, nap["K_m"][b], 0),
                np.where(has, nap["S_h"][b], 0),
                np.where(has, nap["E_h"][b] - E_rp, 0),
                np.where(has, nap["K_h"][b], 0),
                np.where(has, nap["E_Na"][b] - E_rp, 0),
                np.where(has, nap["tau_h_max"][b], 0),
            ]
        )
        uniq, inverse = np.unique(ctx, axis=0, return_inverse=True)
        values = np.empty(len(uniq))
        keys = (
            "R",
            "dE",
            "G_m",
            "C",
            "I_bias_post",
            "has",
            "G_Na",
            "S_m",
            "E_m",
            "K_m",
            "S_h",
            "E_h",
            "K_h",
            "dE_Na",
            "tau_h_max",
        )
        for u, row in enumerate(uniq):
            c = dict(zip(keys, (float(x) for x in row)))
            has_nap = c.pop("has") > 0
            c.pop("I_bias_post")
            if not has_nap:
                for k in ("G_Na", "S_m", "E_m", "K_m", "S_h", "E_h", "K_h", "dE_Na", "tau_h_max"):
                    c.pop(k)
            c["dE_syn"] = c["dE"]
            self.rule_ctx.values = c
            v = self.quantity(raw, "conductance", e, frame.chain, "g_max")
            self.rule_ctx.values = {}
            if v is None:
                return None
            values[u] = v
        return values[inverse.reshape(-1)]

    # ---------------------------------------------------------------- finish
    def finish(self, top: Frame) -> NetworkGraph:
        src = self.root
        cols = {f: np.asarray(v, dtype=np.float64) for f, v in self.cols.items()}
        nap = {f: np.asarray(v, dtype=np.float64) for f, v in self.napcols.items()}
        arrays, type_names, stmt_locs, _ = self.resolve_synapses(cols, nap)
        pre, post, g, E_syn, E_lo, E_hi, styp, sstmt = arrays
        self._check_duplicates(pre, post, styp, sstmt, stmt_locs, type_names)
        # inputs
        inputs: dict[str, InputChannel] = {}
        for name, spec in src.model.inputs.items():
            path = ("inputs", name)
            idx_list = []
            for j, t in enumerate(spec.targets):
                idx = self.resolve_ref(top, t, Raw(t, src, path + ("targets", j)), "in")
                if idx is not None:
                    idx_list.append(idx)
            scale = self.quantity(
                Raw(spec.scale, src, path + ("scale",)), "current", self.file_env(src), (), "scale"
            )
            if idx_list and scale is not None:
                inputs[name] = InputChannel(name, np.unique(np.concatenate(idx_list)), scale)
        stimuli = self.stimuli(inputs)
        record = list(src.model.record)
        for j, pat in enumerate(record):
            if not any(map(name_matcher(pat), self.names)):
                self.errors.add(
                    src.loc(("record", j)),
                    f"record pattern '{pat}' matches no neuron" + did_you_mean(pat, self.names[:2000]),
                    "a glob over neuron names, e.g. 'hc.*'",
                )
        dt = duration = None
        if src.model.simulation is not None:
            sim = src.model.simulation
            dt = self.quantity(Raw(sim.dt, src, ("simulation", "dt")), "time", {}, (), "dt")
            if dt is not None and dt <= 0:
                self.errors.add(src.loc(("simulation", "dt")), "'dt' must be > 0", "a positive time")
            if sim.duration is not None:
                duration = self.quantity(
                    Raw(sim.duration, src, ("simulation", "duration")), "time", {}, (), "duration"
                )
        sources = {s.display: s.digest for s in sorted(self.loader.sources.values(), key=lambda s: s.display)}
        return NetworkGraph(
            names=self.names,
            neurons=cols,
            nap=nap,
            neuron_type=self.ntype,
            neuron_instance=self.ninst,
            neuron_loc=self.nloc,
            pre=pre.astype(np.int64),
            post=post.astype(np.int64),
            syn={"g_max": g, "E_syn": E_syn, "E_lo": E_lo, "E_hi": E_hi},
            syn_type=styp.astype(np.int32),
            syn_stmt=sstmt.astype(np.int32),
            syn_type_names=type_names,
            syn_stmt_locs=stmt_locs,
            instances=self.instances,
            inputs=inputs,
            stimuli=stimuli,
            record=record,
            dt=dt,
            duration=duration,
            sources=sources,
            params={k: str(v) for k, v in self.file_env(src).items()},
        )

    def _check_duplicates(
        self,
        pre: np.ndarray,
        post: np.ndarray,
        styp: np.ndarray,
        sstmt: np.ndarray,
        locs: list[str],
        type_names: list[str],
    ) -> None:
        if len(pre) < 2:
            return
        order = np.lexsort((styp, post, pre))
        p, q, t = pre[order], post[order], styp[order]
        dup = np.nonzero((p[1:] == p[:-1]) & (q[1:] == q[:-1]) & (t[1:] == t[:-1]))[0]
        reported: set[tuple[int, int]] = set()
        for d in dup[:20]:
            s1, s2 = order[d], order[d + 1]
            pair = (int(sstmt[s1]), int(sstmt[s2]))
            if pair in reported:
                continue
            reported.add(pair)
            first, second = sorted(pair)
            loc = _parse_loc(locs[second])
            self.errors.add(
                loc,
                f"duplicate synapse of type '{type_names[t[d]]}' from '{self.names[p[d]]}' to "
                f"'{self.names[q[d]]}'"
                + (
                    f" (also defined at {locs[first]})"
                    if first != second
                    else " (the statement connects the pair twice)"
                ),
                "one synapse per pair and type (use another type or a larger g_max)",
            )

    def stimuli(self, inputs: dict[str, InputChannel]) -> list[dict[str, Any]]:
        src = self.root
        out = []
        for j, st in enumerate(src.model.stimuli):
            path = ("stimuli", j)
            if st.input not in inputs:
                if st.input not in src.model.inputs:
                    self.errors.add(
                        src.loc(path + ("input",)),
                        f"unknown input '{st.input}'{did_you_mean(st.input, src.model.inputs)}",
                        "an input channel declared under 'inputs'",
                    )
                continue
            row: dict[str, Any] = {"input": st.input, "kind": st.kind}
            for key in ("start", "stop", "width", "period", "frequency", "phase"):
                v = getattr(st, key)
                if v is not None:
                    row[key] = self.quantity(Raw(v, src, path + (key,)), STIM_DIMS[key], {}, (), key)
            for key in ("value", "amplitude", "offset"):
                v = getattr(st, key)
                if v is not None:
                    row[key] = self._stim_amount(Raw(v, src, path + (key,)), inputs[st.input].scale, key)
            if st.slope is not None:
                row["slope"] = self._stim_amount(
                    Raw(st.slope, src, path + ("slope",)), inputs[st.input].scale, "slope"
                )
            if st.kind == "csv":
                if not st.file:
                    self.errors.add(src.loc(path), "a csv stimulus needs 'file'", "file: path/to/data.csv")
                    continue
                row["column"] = st.column
                row["loc"] = str(src.loc(path + ("file",)))
                try:
                    row["file"] = str(
                        fileio.resolve_input(
                            src.path.parent,
                            st.file,
                            src.loc(path + ("file",)),
                            self.loader.roots,
                            "cannot read stimulus file",
                            "a CSV file with a header row, relative to this file",
                        )
                    )
                    load_csv(row)
                except SNSError as exc:
                    d = exc.diagnostics[0]
                    where = d.loc if d.loc is not None and d.loc.line > 0 else src.loc(path + ("file",))
                    self.errors.add(where, d.message, d.expected)
                    continue
            needed = tuple(k for k in REQUIRED_KEYS[st.kind] if k != "file")  # csv: checked above
            missing = [k for k in needed if k not in row]
            if missing:
                self.errors.add(
                    src.loc(path),
                    f"a {st.kind} stimulus needs {', '.join(missing)}",
                    f"keys {', '.join(needed)}",
                )
                continue
            if any(v is None for v in row.values() if not isinstance(v, str)):
                continue
            problem = stimulus_problem(row)
            if problem:
                self.errors.add(src.loc(path + (problem[0],)), problem[1], problem[2])
                continue
            if st.kind == "sine" and "frequency" not in row and "period" not in row:
                self.errors.add(
                    src.loc(path),
                    "a sine stimulus needs 'frequency' or 'period'",
                    "frequency: '2 Hz' or period: '500 ms'",
                )
                continue
            out.append(row)
        return out

    def _stim_amount(self, raw: Raw, scale: float, key: str) -> float | None:
        """A stimulus value, amplitude, offset or slope in nA (or nA/ms); see stimuli.to_current."""
        expected = SLOPE_EXPECTED if key == "slope" else AMOUNT_EXPECTED
        v = raw.value
        try:
            q = (
                parse_quantity(v)
                if isinstance(v, int | float) and not isinstance(v, bool)
                else evaluate(str(v), {})
            )
        except (ExprError, UnitError) as exc:
            self.errors.add(raw.src.marks.text_loc(raw.path, getattr(exc, "offset", 0)), str(exc), expected)
            return None
        try:
            return to_current(q, key, scale)
        except UnitError as exc:
            self.errors.add(raw.loc, str(exc), expected)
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


def _parse_loc(text: str) -> Loc:
    m = re.fullmatch(r"(.*):(\d+):(\d+)", text)
    if m:
        return Loc(m.group(1), int(m.group(2)), int(m.group(3)))
    return Loc(text)


def elaborate(root_path: str | Path, params: dict[str, str] | None = None) -> NetworkGraph:
    """Load a network file with its imports and flatten it. Raises SNSError on any problem."""
    loader = Loader()
    root = loader.load(root_path)
    old = sys.getrecursionlimit()
    # each template level costs a few Python frames: make room for the configured depth
    sys.setrecursionlimit(max(old, 12 * fileio.limit("template_depth") + 2000))
    try:
        return Elaborator(loader, root, params).run()
    except RecursionError:
        raise SNSError.at(
            root.loc(()),
            "templates are nested too deeply for the interpreter's stack",
            f"a shallower template hierarchy (or a lower {fileio.LIMITS['template_depth'][0]})",
        ) from None
    finally:
        sys.setrecursionlimit(old)
