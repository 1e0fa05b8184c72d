"""Structural fuzzing: valid networks, parsed, mutated as data, dumped back to YAML (issue 15).

tests/test_fuzz_loader.py mutates the *text* of network files, so most of its examples stop at the
YAML parser or the schema. Here the mutations act on the parsed structure and the result is dumped
as well-formed YAML, so that most examples pass YAML and schema and exercise the semantic checks of
the elaborator (and, when those pass, the compiler):

* values: sign flipped, zero, huge, a unit of another dimension, a value of the wrong type;
* keys: dropped, misspelt, a near-duplicate added (``C`` next to ``c``), swapped for another key;
* references: ``from``/``to``/``type``/``template``/``input``/``targets``/``record``/``extends``/
  port neurons pointed at unknown names, at names of another kind, at unknown ports, at indices out
  of range;
* counts: 0, negative, large; groups resized under a ``one_to_one`` pattern; patterns swapped;
* statements: a list item duplicated (e.g. the same synapse twice) or deleted.

Bases: networks/examples/*.yaml; every template of networks/lib/*.yaml, mutated in a copy of its
library file and instantiated by the wrapper network that ``sns lib NAME --wrap`` prints; and the
valid inline networks of tests/test_fuzz_loader.py. The test asserts that only the project's
SNSError escapes and measures where the examples stop: more than half must get past YAML and schema
(stopping in the elaborator, or compiling). Seeded; 300 examples take about 10 s (measured: 66 stop
at YAML/schema, 156 in the elaborator, 77 compile and run 0.5 ms).
"""

from __future__ import annotations

import copy
import random
import re
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from test_fuzz_loader import GROUPS, LIB, TINY, WITH_IMPORTS

from sns_compiler.compiler import compile_graph
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import SNSError
from sns_compiler.loader import Loader
from sns_compiler.simulator import Simulator
from sns_compiler.testing import wrapper_yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "networks" / "examples"
LIBDIR = ROOT / "networks" / "lib"

SEED = 20261215
N_EXAMPLES = 300

REF_KEYS = {"from", "to", "type", "template", "input", "extends", "neuron"}
REF_LISTS = {"targets", "record"}
UNITS = ["mV", "nA", "ms", "uS", "nF", "Hz", "/mV", "m", "kg", "deg", "nA/ms", ""]
WRONG_TYPES: list[Any] = [None, True, [], {}, [1, 2], {"a": 1}, "five", 7, -3.5, "1e999 nF", "(("]
KEY_POOL = [
    "C", "G_m", "E_r", "R", "I_bias", "V0", "count", "type", "dE", "E_syn", "g_max", "E_lo", "E_hi",
    "lo", "pattern", "from", "to", "targets", "scale", "kind", "value", "start", "width", "period",
    "params", "template", "extends", "nap", "G_Na", "dE_Na", "tau_h_max", "K_m", "K_h", "dir", "neuron",
    "default", "min", "max", "dt", "duration",
]  # fmt: skip
PATTERNS: list[Any] = [
    "one_to_one",
    "all_to_all",
    {"random": {"fan_in": 99}},
    {"random": {"p": 0.5, "seed": 1}},
    {"pairs": [[0, 7]]},
    {"pairs": [[-1, 0]]},
    "diagonal",
    None,
]
QUANTITY = re.compile(r"^\s*(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)\s*([^\s\d(][^()]*)?$")


# ------------------------------------------------------------------------------------ the bases
#: groups joined one to one, so that resizing one of them exercises the pattern's size check
CHAIN = """\
version: 1
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
synapse_types:
  exc: {dE: "220 mV", g_max: "transmission(k=1)"}
  inh: {dE: "-40 mV", g_max: "0.2 uS"}
neurons:
  a: {type: nrn, count: 3}
  b: {type: nrn, count: 3}
  c: {type: nrn, count: 3}
synapses:
  - {from: a, to: b, type: exc, pattern: one_to_one}
  - {from: b, to: c, type: exc, pattern: one_to_one}
  - {from: c, to: a, type: inh, pattern: all_to_all}
inputs:
  drive: {targets: [a], scale: "1 nA"}
stimuli:
  - {input: drive, kind: step, value: 5, start: "0.1 ms"}
record: ["c*"]
"""


def _bases() -> list[tuple[str, str, str | None]]:
    """(id, YAML text, template name or None): the template cases mutate a library file."""
    out: list[tuple[str, str, str | None]] = []
    for p in sorted(EXAMPLES.glob("*.yaml")):
        out.append((f"examples/{p.name}", p.read_text(encoding="utf-8"), None))
    for p in sorted(LIBDIR.glob("*.yaml")):
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
        for name in doc.get("templates", {}):
            out.append((f"lib/{p.name}:{name}", p.read_text(encoding="utf-8"), name))
    for name, text in (("groups", GROUPS), ("tiny", TINY), ("with_imports", WITH_IMPORTS), ("chain", CHAIN)):
        out.append((f"inline/{name}", text, None))
    out.append(("inline/_fuzz_lib (imported)", LIB, "relay"))
    return out


BASES = _bases()


# ---------------------------------------------------------------------------------- the mutator
def _walk(node: Any, path: tuple = ()) -> list[tuple[tuple, Any]]:
    """Every (path, node) below ``node``; a path is a tuple of keys and list indices."""
    out = [(path, node)]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _walk(v, path + (i,))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def _set(doc: Any, path: tuple, value: Any) -> None:
    _get(doc, path[:-1])[path[-1]] = value


def _names(doc: dict) -> list[str]:
    """Names defined in the document (neurons, types, templates, instances, ports, params)."""
    names: set[str] = set()
    for path, node in _walk(doc):
        if isinstance(node, dict) and path and path[-1] in (
            "neurons", "neuron_types", "synapse_types", "templates", "instances", "ports", "inputs",
            "params",
        ):  # fmt: skip
            names.update(str(k) for k in node)
    inst = doc.get("instances", {}) if isinstance(doc.get("instances"), dict) else {}
    names.update(f"{i}.{p}" for i in inst for p in ("in", "out", "left", "drive", "a"))
    return sorted(names)


def _mutate_value(v: Any, rng: random.Random) -> tuple[Any, str]:
    if isinstance(v, bool) or v is None:
        return rng.choice([0, -1, "yes", [v]]), "wrong type"
    if isinstance(v, (int, float)):
        new = rng.choice([-v if v else -1, 0, v * 10**9, -(10**9), 0.5, f"{v} mV", None])
        return new, "number"
    if isinstance(v, str):
        m = QUANTITY.match(v)
        if m:
            num, unit = m.group(1), (m.group(2) or "").strip()
            choice = rng.randrange(5)
            if choice == 0:
                return (num[1:] if num.startswith("-") else "-" + num) + (f" {unit}" if unit else ""), "sign"
            if choice == 1:
                return f"0 {unit}".strip(), "zero"
            if choice == 2:
                return f"{num}e12 {unit}".strip(), "huge"
            if choice == 3:
                return f"{num} {rng.choice([u for u in UNITS if u != unit])}".strip(), "wrong unit"
            return rng.choice(WRONG_TYPES), "wrong type"
        if rng.random() < 0.5:
            return rng.choice(WRONG_TYPES), "wrong type"
        return "-(" + v + ")", "negated expression"
    return rng.choice(WRONG_TYPES), "wrong type"


def mutate(doc: dict, rng: random.Random) -> str:
    """Apply one structural mutation to ``doc`` in place; return a description of it."""
    nodes = _walk(doc)
    kinds = ["value", "value", "value", "key", "ref", "ref", "count", "list"]
    for _ in range(20):  # a kind may find no target in this document: try another
        kind = rng.choice(kinds)
        if kind == "value":
            leaves = [
                (p, v) for p, v in nodes if p and not isinstance(v, (dict, list)) and p[-1] != "version"
            ]
            if not leaves:
                continue
            p, v = rng.choice(leaves)
            new, how = _mutate_value(v, rng)
            _set(doc, p, new)
            return f"value {how} at {p}: {v!r} -> {new!r}"
        if kind == "key":
            maps = [(p, v) for p, v in nodes if isinstance(v, dict) and v and p]
            if not maps:
                continue
            p, m = rng.choice(maps)
            k = rng.choice(list(m))
            op = rng.randrange(4)
            if op == 0:
                del m[k]
                return f"key dropped {p + (k,)}"
            if op == 1:
                new_k = rng.choice([str(k) + "x", str(k)[:-1] or "_", str(k).upper(), str(k).lower() + "_"])
            elif op == 2:
                new_k = str(k).swapcase() if str(k).swapcase() != k else str(k) + "2"
                if new_k in m:
                    continue
                m[new_k] = copy.deepcopy(m[k])
                return f"near-duplicate key {p + (new_k,)} next to {k!r}"
            else:
                new_k = rng.choice(KEY_POOL)
            if new_k in m:
                continue
            items = [(new_k if kk == k else kk, vv) for kk, vv in m.items()]
            m.clear()
            m.update(items)
            return f"key renamed {p + (k,)} -> {new_k!r}"
        if kind == "ref":
            refs = [
                (p, v)
                for p, v in nodes
                if isinstance(v, str) and p and (p[-1] in REF_KEYS or (len(p) > 1 and p[-2] in REF_LISTS))
            ]
            if not refs:
                continue
            p, v = rng.choice(refs)
            others = [n for n in _names(doc) if n != v]
            new = rng.choice(
                [
                    "ghost",
                    v + "x",
                    v[:-1] or "_",
                    f"{v}[99]",
                    f"{v}[3:1]",
                    f"{v.split('.')[0]}.nope",
                    rng.choice(others) if others else "ghost",
                    rng.choice(others) if others else "ghost",
                    "lib.ghost",
                ]
            )
            _set(doc, p, new)
            return f"reference at {p}: {v!r} -> {new!r}"
        if kind == "count":
            counts = [(p, v) for p, v in nodes if p and p[-1] == "count"]
            pats = [(p, v) for p, v in nodes if p and p[-1] == "pattern"]
            groups = [(p, v) for p, v in nodes if len(p) >= 2 and p[-2] == "neurons" and isinstance(v, dict)]
            o2o = [
                v
                for p, v in nodes
                if isinstance(v, dict) and v.get("pattern") == "one_to_one" and isinstance(v.get("from"), str)
            ]
            op = rng.randrange(5)
            if op == 4 and o2o:  # one side of a one_to_one statement resized: the sizes mismatch
                st = rng.choice(o2o)
                group = [g for p, g in groups if p[-1] == st["from"]]
                if group:
                    group[0]["count"] = (group[0].get("count", 1) or 1) + 1
                    return f"one_to_one source {st['from']!r} resized to {group[0]['count']}"
                st["from"] = f"{st['from']}[0:1]" if rng.random() < 0.5 else st["from"]
                st["to"] = f"{st['to']}[0:2]"
                return f"one_to_one statement sliced to unequal sizes: {st['from']} -> {st['to']}"
            if op == 0 and counts:
                p, v = rng.choice(counts)
                new = rng.choice([0, -1, -5, 40, (v + 1) if isinstance(v, int) else 2])
                _set(doc, p, new)
                return f"count at {p}: {v!r} -> {new!r}"
            if op == 1 and groups:
                p, g = rng.choice(groups)
                new = rng.choice([0, -2, 2, 3, 5])
                g["count"] = new
                return f"count {new} added at {p}"
            if op == 2 and pats:
                p, v = rng.choice(pats)
                new = rng.choice(PATTERNS)
                _set(doc, p, new)
                return f"pattern at {p}: {v!r} -> {new!r}"
            syns = [(p, v) for p, v in nodes if p and p[-1] == "synapses" and isinstance(v, list) and v]
            if syns:  # a statement gains a pattern its groups may not fit
                p, lst = rng.choice(syns)
                st = rng.choice(lst)
                if isinstance(st, dict):
                    st["pattern"] = rng.choice(["one_to_one", "all_to_all", {"random": {"fan_in": 3}}])
                    return f"pattern {st['pattern']!r} added to a statement of {p}"
            continue
        if kind == "list":
            lists = [(p, v) for p, v in nodes if isinstance(v, list) and v and p]
            if not lists:
                continue
            p, lst = rng.choice(lists)
            i = rng.randrange(len(lst))
            if rng.random() < 0.6:
                lst.insert(i, copy.deepcopy(lst[i]))
                return f"list item duplicated at {p + (i,)}"
            del lst[i]
            return f"list item deleted at {p + (i,)}"
    return "no mutation"


def _dump(doc: Any) -> str:
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=1000)


# ----------------------------------------------------------------------------------- the runner
#: Bugs this fuzzer found, tolerated so that it keeps looking for new ones; each has a strict-xfail
#: reproduction below. Remove an entry when its bug is fixed (the reproduction then XPASSes).
#: (exception type, message regex, a function name that must be on the traceback)
KNOWN_BUGS: list[tuple[type[BaseException], str, str]] = [
]


def _known_bug(exc: BaseException) -> bool:
    frames = {f.name for f in traceback.extract_tb(exc.__traceback__)}
    return any(isinstance(exc, t) and re.search(rx, str(exc)) and fn in frames for t, rx, fn in KNOWN_BUGS)


def _stage(root: Path) -> str:
    """Where the example stops: 'load' (YAML or schema), 'elaborate', 'compile', or 'ran'."""
    try:
        Loader().load(root)
    except SNSError as exc:
        assert exc.diagnostics and all(d.message for d in exc.diagnostics)
        return "load"
    try:
        graph = elaborate(root)
    except SNSError as exc:
        assert exc.diagnostics and all(d.message for d in exc.diagnostics)
        return "elaborate"
    try:
        net = compile_graph(graph)
        Simulator(net).run(0.5)
    except SNSError as exc:
        assert exc.diagnostics and all(d.message for d in exc.diagnostics)
        return "compile"
    return "ran"


def _lib_copy(d: Path, ident: str) -> Path:
    """The path the mutated library file goes to, next to copies of the files it may import."""
    if ident.startswith("lib/"):
        for p in LIBDIR.glob("*.yaml"):
            (d / p.name).write_text(p.read_text(encoding="utf-8"), encoding="utf-8")
        return d / ident.removeprefix("lib/").split(":")[0]
    return d / "lib.yaml"


def _write_case(d: Path, base: tuple[str, str, str | None], rng: random.Random) -> tuple[Path, str]:
    """Write one mutated example under ``d``; return the root file and the mutations made."""
    ident, text, template = base
    doc = yaml.safe_load(text)
    muts = [mutate(doc, rng) for _ in range(rng.choice([1, 1, 1, 2]))]
    if template is not None:  # a library file: mutate it, instantiate the template from the copy
        lib = _lib_copy(d, ident)
        lib.write_text(_dump(doc), encoding="utf-8")
        root = d / "net.yaml"
        try:
            root.write_text(wrapper_yaml(lib, template), encoding="utf-8")
        except Exception:  # noqa: BLE001 - wrapper_yaml is test tooling, not the code under test
            # the mutant broke the library so that the wrapper cannot even be built from it (the
            # wrapper reads the template's ports): instantiate it by hand instead
            root.write_text(
                _dump({"version": 1, "imports": {"lib": str(lib)},
                       "instances": {"dut": {"template": f"lib.{template}"}}}),
                encoding="utf-8",
            )  # fmt: skip
        if ident.startswith("inline/_fuzz_lib"):
            (d / "_fuzz_lib.yaml").write_text(_dump(doc), encoding="utf-8")
            root.write_text(WITH_IMPORTS, encoding="utf-8")
    else:
        (d / "_fuzz_lib.yaml").write_text(LIB, encoding="utf-8")
        root = d / "net.yaml"
        root.write_text(_dump(doc), encoding="utf-8")
    return root, "; ".join(muts)


def test_structural_mutants_raise_only_snserror_and_mostly_reach_the_elaborator(tmp_path: Path) -> None:
    rng = random.Random(SEED)
    stages: Counter[str] = Counter()
    crashes: list[str] = []
    t0 = time.monotonic()
    for i in range(N_EXAMPLES):
        base = BASES[i % len(BASES)]
        d = tmp_path / f"ex{i}"
        d.mkdir()
        root, what = _write_case(d, base, rng)
        try:
            stages[_stage(root)] += 1
        except Exception as exc:  # anything but SNSError is a bug in the compiler
            if _known_bug(exc):
                stages["known bug"] += 1
                continue
            stages["crash"] += 1
            tb = "".join(traceback.format_exception(exc)[-3:])
            crashes.append(f"#{i} {base[0]}: {what}\n  {type(exc).__name__}: {exc}\n{tb}\n{root.read_text()}")
    elapsed = time.monotonic() - t0
    summary = ", ".join(f"{k} {v}" for k, v in sorted(stages.items()))
    assert not crashes, f"{len(crashes)} mutant(s) escaped with a non-SNSError ({summary}):\n" + "\n".join(
        crashes[:3]
    )
    past_schema = stages["elaborate"] + stages["compile"] + stages["ran"]
    # the point of mutating the structure: most examples get past YAML and schema
    assert past_schema > 0.5 * N_EXAMPLES, summary
    # and the elaborator's checks fire on a good share of them (not only clean compiles)
    assert stages["elaborate"] > 0.25 * N_EXAMPLES, summary
    print(f"{N_EXAMPLES} structural mutants in {elapsed:.1f} s: {summary}")


@pytest.mark.parametrize("base", BASES, ids=[b[0] for b in BASES])
def test_bases_compile_unmutated(base: tuple[str, str, str | None], tmp_path: Path) -> None:
    """The bases themselves are valid: every failure above comes from a mutation."""
    ident, text, template = base
    doc = yaml.safe_load(text)
    if template is not None:
        lib = _lib_copy(tmp_path, ident)
        lib.write_text(_dump(doc), encoding="utf-8")
        root = tmp_path / "net.yaml"
        root.write_text(wrapper_yaml(lib, template), encoding="utf-8")
        if ident.startswith("inline/_fuzz_lib"):
            (tmp_path / "_fuzz_lib.yaml").write_text(_dump(doc), encoding="utf-8")
            root.write_text(WITH_IMPORTS, encoding="utf-8")
    else:
        (tmp_path / "_fuzz_lib.yaml").write_text(LIB, encoding="utf-8")
        root = tmp_path / "net.yaml"
        root.write_text(_dump(doc), encoding="utf-8")
    assert _stage(root) == "ran"


def test_the_mutator_is_seeded() -> None:
    a = [mutate(yaml.safe_load(GROUPS), random.Random(7)) for _ in range(5)]
    b = [mutate(yaml.safe_load(GROUPS), random.Random(7)) for _ in range(5)]
    assert a == b and a[0] != "no mutation"


# --- reproductions of the bugs the fuzzer found ----------------------------------------------------
def test_nap_neuron_driven_far_below_rest_does_not_crash(tmp_path: Path) -> None:
    # the NaP update divided by τ_h(V) = τ_h,max·h∞·sqrt(z), and z = K_h·exp(S_h(E_h − V))
    # underflows to 0 once a neuron is driven below about E_h − 745/|S_h| (−15 V for S_h = −0.05):
    # a ZeroDivisionError the fuzzer found; the kernel now sets h = h∞ there
    # found as: inline/with_imports, stimulus value 1 -> -1e9 (× scale 2 nA) into the NaP neuron p
    f = tmp_path / "deep.yaml"
    f.write_text('version: 1\nneurons:\n  p: {I_bias: "-1e9 nA", nap: {G_Na: "1 uS"}}\n')
    sim = Simulator(compile_graph(elaborate(f)))
    rec = sim.run(1.0)
    assert rec.V.shape[1] == 1 and np.isfinite(rec.V).all()
    assert sim.h[0] == 1.0  # h∞ far below E_h
