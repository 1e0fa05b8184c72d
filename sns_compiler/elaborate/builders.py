"""Builders, one registered function per statement kind and per connection-pattern kind.

A body is elaborated by calling, for each statement kind in registration order (neurons, then
instances, then synapses), its builder on every statement of that kind; a synapse statement's
pairs come from the builder of its pattern kind. Adding a kind is adding a field to
:class:`sns_compiler.models.Body` (or :class:`sns_compiler.models.Pattern`) and one function here
decorated with :func:`statement` (or :func:`pattern`), in the style of Nengo's builder registry.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import fileio
from ..errors import Loc, SNSError
from ..fields import NAP, NAP_STATE, NEURON, bound_problem
from ..graph import InstanceInfo
from ..models import InstanceSpec, NeuronSpec, Pattern, PortSpec, SynapseSpec, Template
from .defaults import NAP_DEFAULTS, NEURON_DEFAULTS, NEURON_DIMS, SYN_DIMS
from .results import Frame, NeuronValues, PendingSynapses, Raw
from .scope import BUILTIN_NEURON
from .seeds import random_seed

if TYPE_CHECKING:
    from .core import Elaborator

#: a statement builder: (elaborator, frame, key or index, statement model)
StatementBuilder = Callable[["Elaborator", Frame, Any, Any], None]
"""Signature of a statement builder: (elaborator, frame, key or index, statement model)."""
#: a pattern builder: (elaborator, frame, statement, YAML path, pre, post, pattern, location)
#: -> (pre indices, post indices, g_max per pair from a file or None), or None on an error
Pairs = tuple[np.ndarray, np.ndarray, np.ndarray | None]
"""The pairs a pattern builder returns: (pre indices, post indices, g_max per pair from a file or
None)."""
PatternBuilder = Callable[
    ["Elaborator", Frame, SynapseSpec, tuple, np.ndarray, np.ndarray, Pattern | None, Loc], Pairs | None
]
"""Signature of a pattern builder: (elaborator, frame, statement, YAML path, pre, post, pattern,
location) -> pairs, or None after an error."""

#: statement kind (a field of models.Body) -> builder, in the order bodies are built
STATEMENTS: dict[str, StatementBuilder] = {}
"""Statement kind (a field of models.Body) -> its builder, in the order bodies are built."""
#: pattern kind (a field of models.Pattern) -> builder
PATTERNS: dict[str, PatternBuilder] = {}
"""Pattern kind (a field of models.Pattern) -> its builder."""


def statement(kind: str) -> Callable[[StatementBuilder], StatementBuilder]:
    """Register the builder of the statements under ``kind`` in a body."""

    def register(fn: StatementBuilder) -> StatementBuilder:
        STATEMENTS[kind] = fn
        return fn

    return register


def pattern(kind: str) -> Callable[[PatternBuilder], PatternBuilder]:
    """Register the builder of connection pattern ``kind``."""

    def register(fn: PatternBuilder) -> PatternBuilder:
        PATTERNS[kind] = fn
        return fn

    return register


# ------------------------------------------------------------------------------------ neurons
@statement("neurons")
def build_neuron(el: Elaborator, frame: Frame, name: str, spec: NeuronSpec) -> None:
    """A neuron or group: its type's fields overridden by the statement's, evaluated, appended."""
    path = frame.path + ("neurons", name)
    tname = spec.type or BUILTIN_NEURON
    traw = Raw(tname, frame.src, path + ("type",) if spec.type else path)
    fields, tdef = el._type_fields(frame, "neuron_types", tname, traw)
    if tdef is None and not (
        tname == BUILTIN_NEURON and el._lookup_quiet(frame, "neuron_types", tname) is None
    ):
        return
    for fname in spec.model_fields_set:
        value = getattr(spec, fname)
        if fname in ("type", "count", "doc") or value is None:
            continue
        if fname == "nap":
            for nf in value.model_fields_set | {"G_Na"}:
                fields[f"nap.{nf}"] = Raw(getattr(value, nf), frame.src, path + ("nap", nf))
            fields["nap"] = Raw(True, frame.src, path + ("nap",))
            continue
        fields[fname] = Raw(value, frame.src, path + (fname,))

    def compute() -> NeuronValues | None:
        return neuron_values(el, frame, fields, path)

    values = compute()
    if values is None:
        return
    loc = frame.src.loc(path, key=True)
    chain = frame.chain
    count = spec.count
    full = frame.prefix + name
    start = len(el.table)
    n = 1 if count is None else count
    if start + n > fileio.limit("neurons"):
        err = fileio.limit_error(loc, "neurons", f"{start + n:,} neurons")
        raise err.with_note(chain[-1]) if chain else err
    names = [full] if count is None else [f"{full}[{i}]" for i in range(n)]
    el.table.add(names, values, tname, frame.instance, str(loc), compute)
    frame.neurons[name] = (start, n if count is not None else 0)


def neuron_values(el: Elaborator, frame: Frame, fields: dict[str, Raw], path: tuple) -> NeuronValues | None:
    """The canonical values of one neuron statement (errors recorded; None if any)."""
    chain = frame.chain
    vals: dict[str, float | None] = {}
    for f in ("C", "G_m", "E_r", "I_bias", "R"):
        raw = fields.get(f) or Raw(NEURON_DEFAULTS[f], frame.src, path)
        vals[f] = el.quantity(raw, NEURON_DIMS[f], el.env_of(raw, frame), chain, f)
    if "V0" in fields:
        vals["V0"] = el.quantity(fields["V0"], "voltage", el.env_of(fields["V0"], frame), chain, "V0")
    else:
        vals["V0"] = vals["E_r"]
    ok = all(v is not None for v in vals.values())
    if ok:
        for f, decl in NEURON.items():
            problem = bound_problem(decl, vals[f])  # type: ignore[arg-type]
            if problem:
                raw = fields.get(f) or Raw(None, frame.src, path)
                el.errors.add(raw.loc, problem, decl.expected)
                ok = False
    nap = nap_values(el, frame, fields, vals, path) if "nap" in fields else None
    if nap is False:
        ok = False
    for f, decl in NAP_STATE.items():
        if f not in fields:
            continue
        if "nap" not in fields:
            el.errors.add(
                fields[f].loc,
                f"'{f}' is an initial NaP gate state, but this neuron has no NaP channel",
                f"a 'nap' entry on the neuron or its type, or no '{f}'",
                chain,
            )
            ok = False
            continue
        v = el.quantity(fields[f], decl.dim, el.env_of(fields[f], frame), chain, f)
        problem = None if v is None else bound_problem(decl, v)
        if problem:
            el.errors.add(fields[f].loc, problem, decl.expected, chain)
        if v is None or problem:
            ok = False
        elif nap:
            nap[f] = v
    if not ok:
        return None
    return vals, (nap or None)  # type: ignore[return-value]


def nap_values(
    el: Elaborator, frame: Frame, fields: dict[str, Raw], vals: dict[str, float | None], path: tuple
) -> dict[str, float] | bool:
    """A neuron's NaP parameters, absolute (mV), with G_Na's rules seeing the neuron's values."""
    chain = frame.chain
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
        return el.quantity(raw, dim, el.env_of(raw, frame), chain, key)

    for absn, reln in (("E_Na", "dE_Na"), ("E_m", "dE_m"), ("E_h", "dE_h")):
        if f"nap.{absn}" in fields and f"nap.{reln}" in fields:
            el.errors.add(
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
            el.errors.add(fields.get(f"nap.{decl.name}", Raw(0, frame.src, path)).loc, problem, decl.expected)
            ok = False
    if out["tau_m"] > 0 and out["tau_m_max"] > 0:
        el.errors.add(
            fields.get("nap.tau_m_max", Raw(0, frame.src, path)).loc,
            "both tau_m (a constant m-gate time constant) and tau_m_max (a voltage-dependent one) are given",
            "one of them",
        )
        ok = False
    # the rule context: a neuron's own parameters, relative to its rest
    el.rule_ctx.values = {
        "G_m": vals["G_m"],  # type: ignore[dict-item]
        "R": vals["R"],  # type: ignore[dict-item]
        "C": vals["C"],  # type: ignore[dict-item]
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
    el.rule_ctx.values = {}
    if g is None:
        return False
    problem = bound_problem(NAP["G_Na"], g)
    if problem:
        el.errors.add(fields["nap.G_Na"].loc, problem, NAP["G_Na"].expected)
        ok = False
    out["G_Na"] = g
    return out if ok else False


# ------------------------------------------------------------------------------------ instances
@statement("instances")
def build_instance(el: Elaborator, frame: Frame, name: str, spec: InstanceSpec) -> None:
    """A template instance: its parameters, its body (recursively), then its ports."""
    path = frame.path + ("instances", name)
    raw = Raw(spec.template, frame.src, path + ("template",))
    tdef = el.lookup(frame, "templates", spec.template, raw)
    if tdef is None:
        return
    template: Template = tdef.model
    full = frame.prefix + name
    loc = frame.src.loc(path, key=True)
    if id(tdef) in el._template_stack:
        el.errors.add(
            frame.src.loc(path + ("template",)),
            f"template '{spec.template}' instantiates itself (through '{full}')",
            "a template hierarchy without cycles",
            frame.chain,
        )
        return
    note = f"in instance '{full}' of template '{spec.template}' at {loc}"
    chain = frame.chain + (note,)
    el.n_instances += 1
    # the whole subtree's size is known from the definitions: refuse a template that would
    # expand beyond the limits before building any of it (a self-doubling template is 2^depth)
    sub_neurons, sub_instances = el._template_size(tdef, ())
    if el.n_instances + sub_instances > fileio.limit("instances"):
        raise fileio.limit_error(
            loc,
            "instances",
            f"instance '{full}' of '{spec.template}' expanding to {sub_instances + 1:,} instances",
        ).with_note(note)
    if len(el.table) + sub_neurons > fileio.limit("neurons"):
        raise fileio.limit_error(
            loc, "neurons", f"instance '{full}' of '{spec.template}' expanding to {sub_neurons:,} neurons"
        ).with_note(note)
    if len(el._template_stack) >= fileio.limit("template_depth"):
        raise fileio.limit_error(
            loc, "template_depth", f"template nesting {len(el._template_stack) + 1} levels deep"
        ).with_note(note)

    def env_values() -> dict:
        given = {k: Raw(v, frame.src, path + ("params", k)) for k, v in spec.params.items()}
        given.update(el.instance_given(full))
        return el.param_env(
            template.params, tdef.src, tdef.path + ("params",), given, frame.env, chain, loc, spec.template
        )

    env = env_values()
    el.env_steps.append((env, env_values))
    info = InstanceInfo(
        full, spec.template, str(loc), {k: str(v) for k, v in env.items()}, first=len(el.table)
    )
    sub = Frame(full + ".", tdef.src, template, tdef.path, env, chain, info=info)
    el.instance_envs[full] = env
    el._template_stack.append(id(tdef))
    try:
        el.body(sub)
    finally:
        el._template_stack.pop()
    info.stop = len(el.table)
    # ports
    for pname, pspec in template.ports.items():
        ps = pspec if isinstance(pspec, PortSpec) else PortSpec(neuron=pspec)
        ppath = tdef.path + ("ports", pname) + (("neuron",) if isinstance(pspec, PortSpec) else ())
        idx = el.resolve_ref(sub, ps.neuron, Raw(ps.neuron, tdef.src, ppath), want=None)
        if idx is not None:
            info.ports[pname] = (ps.dir, list(idx))
    el.instances[full] = info
    frame.subs[name] = info


# ------------------------------------------------------------------------------------ synapses
@statement("synapses")
def build_synapses(el: Elaborator, frame: Frame, i: int, spec: SynapseSpec) -> None:
    """A synapse statement: its endpoints and pairs now, its values once all neurons exist."""
    path = frame.path + ("synapses", i)
    pre = el.resolve_ref(frame, spec.from_, Raw(spec.from_, frame.src, path + ("from",)), "out")
    post = el.resolve_ref(frame, spec.to, Raw(spec.to, frame.src, path + ("to",)), "in")
    traw = Raw(spec.type, frame.src, path + ("type",))
    fields, tdef = el._type_fields(frame, "synapse_types", spec.type, traw)
    if pre is None or post is None or tdef is None:
        return
    for fname in spec.model_fields_set:
        if fname in SYN_DIMS and getattr(spec, fname) is not None:
            fields[fname] = Raw(getattr(spec, fname), frame.src, path + (fname,))
    pairs = connect(el, frame, spec, path, pre, post)
    if pairs is None:
        return
    a, b, gfile = pairs
    el.pending.append(PendingSynapses(frame, spec, i, a, b, gfile, tdef, fields))


def connect(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray
) -> Pairs | None:
    """The statement's pattern kind (one_to_one, all_to_all, ..., or the default for a single
    neuron on either side), built by that kind's registered builder."""
    p = spec.pattern
    loc = frame.src.loc(path + ("pattern",)) if p is not None else frame.src.loc(path)
    kind = p if isinstance(p, str) else None
    if p is not None and not isinstance(p, str):
        set_keys = [k for k in PATTERNS if getattr(p, k) is not None]
        if len(set_keys) != 1:
            el.errors.add(
                loc,
                f"a pattern needs exactly one kind, found {len(set_keys)} ({', '.join(set_keys) or 'none'})",
                "one of " + ", ".join(PATTERNS),
                frame.chain,
            )
            return None
        kind = set_keys[0]
    npre, npost = len(pre), len(post)
    if kind is None:
        if npre == 1 or npost == 1 or npre == npost == 1:
            kind = "all_to_all"
        else:
            el.errors.add(
                frame.src.loc(path),
                f"'{spec.from_}' ({npre} neurons) to '{spec.to}' ({npost} neurons) "
                "needs a connection pattern",
                "pattern: " + ", ".join(list(PATTERNS)[:-1]) + " or " + list(PATTERNS)[-1],
                frame.chain,
            )
            return None
    return PATTERNS[kind](el, frame, spec, path, pre, post, None if isinstance(p, str) else p, loc)


@pattern("one_to_one")
def one_to_one(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray,
    p: Pattern | None, loc: Loc,
) -> Pairs | None:  # fmt: skip
    """pre[i] → post[i] for groups of equal size."""
    npre, npost = len(pre), len(post)
    el._count_synapses(frame, loc, npre)
    if npre != npost:
        el.errors.add(
            loc,
            f"one_to_one needs groups of equal size, found {npre} and {npost}",
            "equal sizes",
            frame.chain,
        )
        return None
    return pre, post, None


@pattern("all_to_all")
def all_to_all(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray,
    p: Pattern | None, loc: Loc,
) -> Pairs | None:  # fmt: skip
    """Every pre to every post (pre-major order)."""
    npre, npost = len(pre), len(post)
    el._count_synapses(frame, loc, npre * npost, f"all_to_all between {npre} and {npost} neurons")
    return np.repeat(pre, npost), np.tile(post, npre), None


@pattern("pairs")
def pairs(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray,
    p: Pattern | None, loc: Loc,
) -> Pairs | None:  # fmt: skip
    """Explicit (pre, post) index pairs into the two groups."""
    assert p is not None and p.pairs is not None
    big = [k for k, (i, j) in enumerate(p.pairs) if not (-(2**62) < i < 2**62 and -(2**62) < j < 2**62)]
    if big:
        el.errors.add(
            frame.src.loc(path + ("pattern", "pairs", big[0])),
            f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
            f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
            frame.chain,
        )
        return None
    el._count_synapses(frame, loc, len(p.pairs))
    arr = np.asarray(p.pairs, dtype=np.int64).reshape(-1, 2)
    return el._pairs(frame, loc, arr, pre, post, None)


@pattern("random")
def random(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray,
    p: Pattern | None, loc: Loc,
) -> Pairs | None:  # fmt: skip
    """A fixed fan-in or a connection probability, drawn with the statement's seed
    (:mod:`.seeds`)."""
    assert p is not None
    npre, npost = len(pre), len(post)
    r = p.random
    assert r is not None
    seed = random_seed(el, frame, path, r)
    if seed is None:
        return None
    rng = np.random.Generator(np.random.PCG64(seed))
    same = np.array_equal(pre, post)
    if (r.fan_in is None) == (r.p is None):
        el.errors.add(
            loc,
            "random needs exactly one of 'fan_in' or 'p'",
            "random: {fan_in: 10, seed: 1}",
            frame.chain,
        )
        return None
    a_list, b_list = [], []
    if r.fan_in is not None:
        el._count_synapses(frame, loc, npost * r.fan_in, f"random fan_in {r.fan_in} into {npost} neurons")
    else:
        el._count_synapses(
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
            el.errors.add(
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


@pattern("file")
def from_file(
    el: Elaborator, frame: Frame, spec: SynapseSpec, path: tuple, pre: np.ndarray, post: np.ndarray,
    p: Pattern | None, loc: Loc,
) -> Pairs | None:  # fmt: skip
    """Rows of pre, post[, g_max in µS] from a .npy or .csv file next to the network file."""
    assert p is not None
    floc = frame.src.loc(path + ("pattern", "file"))
    try:
        fpath = fileio.resolve_input(
            frame.src.path.parent,
            str(p.file),
            floc,
            el.loader.roots,
            "connection file",
            "a .npy or .csv file relative to this file",
        )
        data = fileio.read_input_bytes(fpath, floc, f"connection file '{p.file}'")
    except SNSError as exc:
        el.errors.extend(exc.with_note(frame.chain[-1]) if frame.chain else exc)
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
        el.errors.add(
            floc,
            f"cannot read connection file '{p.file}' ({reason})",
            "rows of pre, post[, g_max in µS]",
            frame.chain,
        )
        return None
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "iuf":
        el.errors.add(
            floc,
            f"connection file '{p.file}' does not hold numbers"
            + (f" (dtype {arr.dtype})" if isinstance(arr, np.ndarray) else " (an archive)"),
            "an integer or float array of pre, post[, g_max in µS]",
            frame.chain,
        )
        return None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        el.errors.add(
            floc,
            f"connection file '{p.file}' has shape {arr.shape}",
            "an (n, 2) or (n, 3) array",
            frame.chain,
        )
        return None
    g = arr[:, 2].astype(np.float64) if arr.shape[1] == 3 else None
    ij = arr[:, :2]
    if ij.dtype.kind == "f" and np.all(np.isfinite(ij)) and np.any(np.abs(ij) >= 2**62):
        el.errors.add(
            floc,
            f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
            f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
            frame.chain,
        )
        return None
    if ij.dtype.kind == "f" and not np.all(np.equal(np.mod(ij, 1), 0)):
        el.errors.add(
            floc,
            "connection indices must be integers",
            "integer pre and post indices",
            frame.chain,
        )
        return None
    el._count_synapses(frame, floc, len(ij))
    return el._pairs(frame, floc, ij.astype(np.int64), pre, post, g)
