"""Property test: mutated network files only ever fail with the project's own SNSError.

Valid files (the examples and a few inline ones) are mutated at random: lines deleted, duplicated,
swapped or re-indented, tokens replaced from a pool of troublesome values, unicode inserted, the
file truncated. Elaboration (and, when it succeeds, compilation and a 1 ms simulation) must either
succeed or raise :class:`SNSError`, never anything else; and every diagnostic of the loader and
elaborator points into a file at line ≥ 1, except 'file not found' style diagnostics whose file as
a whole is the position (line 0 by design: there is no line to point at).
"""

from __future__ import annotations

import itertools
import re
import shutil
import traceback
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sns_compiler.compiler import compile_graph
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import SNSError
from sns_compiler.simulator import Simulator

EXAMPLES = Path(__file__).parent.parent / "networks" / "examples"

LIB = """\
version: 1
neuron_types:
  base: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
  pacer:
    extends: base
    nap: {G_Na: "nap_rest_at_R()", dE_Na: "110 mV", dE_m: "20 mV"}
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
  inh: {E_syn: "-100 mV", E_lo: "-60 mV", E_hi: "-40 mV", g_max: "0.2 uS"}
templates:
  relay:
    params:
      k: {default: 0.5, min: 0.1, max: 0.9}
    synapse_types:
      t: {dE: "200 mV", g_max: "transmission(k=k)"}
    neurons:
      a: {type: base}
      b: {type: base}
    synapses:
      - {from: a, to: b, type: t}
    ports:
      in: {dir: in, neuron: a}
      out: {dir: out, neuron: b}
"""

WITH_IMPORTS = """\
version: 1
imports:
  - _fuzz_lib.yaml
  - {path: _fuzz_lib.yaml, as: lib}
params:
  gain: 0.7
instances:
  r1: {template: relay, params: {k: gain}}
  r2: {template: lib.relay}
neurons:
  p: {type: lib.pacer, V0: "-50 mV"}
synapses:
  - {from: r1.out, to: r2.in, type: exc}
  - {from: p, to: r1.in, type: lib.inh}
inputs:
  drive: {targets: [r1.in, p], scale: "2 nA"}
stimuli:
  - {input: drive, kind: pulse, value: 1, start: "0 ms", width: "0.5 ms", period: "2 ms"}
record: ["r1.*", "p"]
simulation: {dt: "0.1 ms", duration: "1 ms"}
"""

GROUPS = """\
version: 1
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV"}
synapse_types:
  exc: {dE: "100 mV", g_max: "addition(k=0.2)"}
  inh: {dE: "-40 mV", g_max: "0.05 uS", lo: "0 mV", R: "20 mV"}
neurons:
  a: {type: nrn, count: 4}
  b: {type: nrn, count: 4, I_bias: "1 nA"}
  c: {count: 3}
synapses:
  - {from: a, to: b, type: exc, pattern: one_to_one}
  - {from: b, to: a, type: inh, pattern: all_to_all}
  - {from: a, to: c, type: inh, pattern: {pairs: [[0, 1], [3, 2]]}}
  - {from: c, to: c, type: exc, pattern: {random: {fan_in: 2, seed: 3}}}
  - {from: "a[1:3]", to: "c[0]", type: exc, g_max: "0.01 uS"}
inputs:
  in: {targets: ["a[0]", c]}
stimuli:
  - {input: in, kind: sine, amplitude: 2, frequency: "50 Hz"}
  - {input: in, kind: ramp, slope: "0.1 nA/ms", start: "0.2 ms"}
record: ["a*", "c*"]
"""

TINY = """\
version: 1
neurons:
  x: {C: "2 * 2.5 nF", E_r: "-70 mV + 10 mV"}
  y: {}
synapse_types:
  s: {E_syn: "0 mV", g_max: "max(0.1 uS, 0.05 uS)"}
synapses:
  - {from: x, to: y, type: s}
"""

INLINE = {"with_imports.yaml": WITH_IMPORTS, "groups.yaml": GROUPS, "tiny.yaml": TINY}
BASES: list[tuple[str, str]] = [(p.name, p.read_text()) for p in sorted(EXAMPLES.glob("*.yaml"))]
BASES += list(INLINE.items())

POOL = [
    '"5 mV"',
    "-1",
    "0",
    "[]",
    "{}",
    '"transmission(k=9)"',
    '"mV"',
    '"a.b.c"',
    "null",
    "~",
    "!!python/object:os.system",
    "!!python/object/apply:os.system ['true']",
    "!!binary aGVsbG8=",
    "!!set {a, b}",
    "&anchor",
    "*alias",
    "<<",
    '"1e999 nF"',
    '"(((1"',
    "\"__import__('os')\"",
    "yes",
    ".nan",
    "-.inf",
    "99999999999999999999",
    '"x" "y"',
    "'",
    '"',
    "{",
    "[",
    ":",
    "- ",
    "#",
    "|",
    ">",
    "%YAML 1.1",
    "---",
    "...",
    "\t",
    "r1.in",
    "nonspiking",
    "relay",
    "one_to_one",
    "{random: {fan_in: 100}}",
    "{file: missing.npy}",
    '"hc.*"',
    '"2 ** 200"',
    '"0 nF"',
    '"5 nFF"',
    "_fuzz_lib.yaml",
    "with_imports.yaml",
    "\u00b5S",
    "\u2028",
    "\ufeff",
    "\U0001f9e0",
]

TOKEN = re.compile(r"\"[^\"\n]*\"|'[^'\n]*'|[^\s{}\[\],:]+")

mutation = st.tuples(
    st.sampled_from(["delete", "duplicate", "swap", "indent", "replace", "insert", "truncate", "value"]),
    st.integers(0, 10_000),
    st.integers(0, 10_000),
    st.sampled_from(POOL) | st.text(min_size=1, max_size=4),
)


def mutate(text: str, ops: list[tuple[str, int, int, str]]) -> str:
    for kind, a, b, tok in ops:
        lines = text.split("\n")
        i, j = a % len(lines), b % len(lines)
        if kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "indent":
            line = lines[i].lstrip(" ")
            lines[i] = (" " * (b % 7) if b % 5 else "\t") + line
        elif kind == "replace":
            spans = [m.span() for m in TOKEN.finditer(lines[i])]
            if spans:
                s, e = spans[b % len(spans)]
                lines[i] = lines[i][:s] + tok + lines[i][e:]
        elif kind == "value":
            k = lines[i].find(": ")
            if k >= 0:
                lines[i] = lines[i][: k + 2] + tok
        elif kind == "insert":
            pos = b % (len(lines[i]) + 1)
            lines[i] = lines[i][:pos] + tok + lines[i][pos:]
        elif kind == "truncate":
            joined = "\n".join(lines)
            return joined[: a % (len(joined) + 1)]
        text = "\n".join(lines) if lines else ""
    return text


def _check_diagnostics(exc: SNSError, stage: str) -> None:
    assert exc.diagnostics, "an SNSError without diagnostics"
    for d in exc.diagnostics:
        assert d.message, d
        if stage != "load":
            continue  # compile/simulate errors may be about the run, not a place in a file
        assert d.loc is not None, f"diagnostic without a location: {d}"
        assert d.loc.file, d
        if d.loc.line < 1:
            assert re.search(r"not found|directory|cannot read", d.message), f"no line for: {d}"
        else:
            assert d.loc.col >= 1, d


_counter = itertools.count()

#: Compiler bugs the fuzzer found, tolerated here so that it keeps looking for new ones; each one
#: has a strict-xfail reproduction below. Remove an entry when its bug is fixed.
KNOWN_BUGS: list[tuple[type[BaseException], str, str]] = [
]


def _known_bug(exc: BaseException) -> bool:
    frames = {f.name for f in traceback.extract_tb(exc.__traceback__)}
    return any(
        isinstance(exc, t) and re.search(rx, str(exc)) and (not fn or fn in frames)
        for t, rx, fn in KNOWN_BUGS
    )


@settings(
    max_examples=300,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(base=st.sampled_from(BASES), ops=st.lists(mutation, min_size=1, max_size=3), lib=st.booleans())
def test_mutated_files_raise_only_snserror(
    base: tuple[str, str], ops: list[tuple[str, int, int, str]], lib: bool, tmp_path: Path
) -> None:
    d = tmp_path / f"ex{next(_counter)}"
    d.mkdir()
    name, text = base
    # the import's target is intact unless the mutation is aimed at it
    (d / "_fuzz_lib.yaml").write_text(mutate(LIB, ops) if lib and name == "with_imports.yaml" else LIB)
    root = d / name
    root.write_text(text if lib and name == "with_imports.yaml" else mutate(text, ops), encoding="utf-8")
    try:
        graph = elaborate(root)
    except SNSError as exc:
        _check_diagnostics(exc, "load")
        return
    except Exception as exc:
        if _known_bug(exc):
            return
        raise
    try:
        net = compile_graph(graph)
        Simulator(net).run(1.0)
    except SNSError as exc:
        _check_diagnostics(exc, "run")
    finally:
        shutil.rmtree(d, ignore_errors=True)


@pytest.mark.parametrize(("name", "text"), BASES, ids=[b[0] for b in BASES])
def test_bases_are_valid(name: str, text: str, tmp_path: Path) -> None:
    (tmp_path / "_fuzz_lib.yaml").write_text(LIB)
    (tmp_path / name).write_text(text)
    net = compile_graph(elaborate(tmp_path / name))
    Simulator(net).run(1.0)


# --- reproductions of the bugs the fuzzer found ------------------------------------------------
def test_control_character_is_an_snserror(tmp_path: Path) -> None:
    f = tmp_path / "ctrl.yaml"
    f.write_text("version: 1\ndoc: a\x1fb\n")
    with pytest.raises(SNSError) as info:
        elaborate(f)
    (d,) = info.value.diagnostics
    assert d.loc is not None and (d.loc.line, d.loc.col) == (2, 7)


def test_record_group_member(tmp_path: Path) -> None:
    f = tmp_path / "rec.yaml"
    f.write_text('version: 1\nneurons:\n  c: {count: 3}\nrecord: ["c[2]"]\n')
    assert elaborate(f).record == ["c[2]"]
