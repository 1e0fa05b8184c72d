"""The corpus of broken network files: every problem is reported as ``file:line:col: what; expected``.

Each case names a file under ``tests/bad_inputs/`` and the diagnostics it must produce, all at once:
(file the diagnostic points into, line, column, a substring of the message, a substring of the
'expected' part). Files whose names start with ``_`` are helpers imported by other cases.

Cases marked ``xfail(strict=True)`` document compiler bugs: they fail today and will start passing
(and then fail as XPASS, so the marker must be removed) once the compiler is fixed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from sns_compiler.cli import main
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import Diagnostic, SNSError

HERE = Path(__file__).parent
BAD = HERE / "bad_inputs"
DOC = HERE.parent / "docs" / "language.md"


@dataclass(frozen=True)
class D:
    """One expected diagnostic."""

    line: int
    col: int
    message: str
    expected: str = ""
    file: str = ""  # basename of the file the diagnostic points into; default: the case file
    exact: bool = False  # the expected part must equal `expected`, not merely contain it


def case(name: str, *diags: D, bug: str = "") -> object:
    marks = [pytest.mark.xfail(strict=True, reason=bug)] if bug else []
    return pytest.param(name, diags, id=name.removesuffix(".yaml"), marks=marks)


CASES = [
    # --- YAML level -------------------------------------------------------------------------
    case("yaml_syntax.yaml", D(4, 4, "YAML syntax error", "valid YAML")),
    case("tab_indent.yaml", D(3, 1, "'\\t'", "valid YAML")),
    case("python_tag.yaml", D(2, 6, "python/object:os.system' is not allowed", "plain YAML values")),
    case(
        "duplicate_key.yaml",
        D(4, 3, "duplicate key 'a' (first defined at line 3, column 3)", "each key once"),
    ),
    case("merge_key.yaml", D(6, 5, "merge keys ('<<') are not supported", "explicit keys")),
    case("not_a_mapping.yaml", D(1, 1, "must be a mapping, found list", "keys such as 'version'")),
    case("not_utf8.yaml", D(1, 1, "not UTF-8 text", "a UTF-8 YAML file")),
    # --- schema level -----------------------------------------------------------------------
    case("missing_version.yaml", D(1, 1, "missing required key 'version'", "a 'version' entry")),
    # the only version is 1: the expected part must be exactly "1", not merely contain a "1"
    case("wrong_version.yaml", D(1, 10, "'version': found 2", "1", exact=True)),
    case(
        "unknown_top_key.yaml",
        D(
            2,
            1,
            "unknown key 'neuron' (did you mean 'neurons'?)",
            "one of: neuron_types, synapse_types, neurons",
        ),
    ),
    case(
        "unknown_neuron_type_key.yaml",
        D(3, 20, "unknown key 'G_mm' (did you mean 'G_m'?)", "one of: extends, C, G_m"),
    ),
    case("list_for_mapping.yaml", D(3, 3, "'neurons': found ['a', 'b']", "a mapping")),
    case(
        "count_zero.yaml",
        D(3, 14, "'neurons.a.count': found 0", "greater than or equal to 1"),
    ),
    case(
        "random_p_too_large.yaml",
        D(8, 55, "'synapses.0.pattern.random.p': found 2", "less than or equal to 1"),
    ),
    case(
        "imports_not_string.yaml",
        D(2, 11, "'imports.0': found 5", "a string or a mapping"),
    ),
    # --- units and quantities ---------------------------------------------------------------
    case("bare_unit.yaml", D(3, 13, "a bare unit 'mV' needs a number", "a voltage such as '-60 mV'")),
    case(
        "number_without_unit.yaml", D(3, 10, "'C': the number 5 has no unit", "a capacitance such as '5 nF'")
    ),
    case("wrong_dimension.yaml", D(3, 11, "'C' must be a capacitance, found a voltage", "a capacitance")),
    case("unknown_unit.yaml", D(3, 13, "unknown unit 'nFF'; did you mean 'nF'?", "a capacitance")),
    case("bad_expression_syntax.yaml", D(5, 20, "unexpected '*'", "a voltage")),
    case(
        "unknown_name_in_expression.yaml", D(5, 13, "unknown name 'bsae'; did you mean 'base'?", "a voltage")
    ),
    # --- value ranges -----------------------------------------------------------------------
    case("capacitance_not_positive.yaml", D(3, 10, "'C' must be > 0, found 0 nF", "a positive capacitance")),
    case("gm_negative.yaml", D(3, 14, "'G_m' must be > 0, found -1 µS", "a positive conductance")),
    case("neuron_r_zero.yaml", D(3, 10, "'R' must be > 0, found 0 mV", "a positive voltage")),
    case("nap_g_na_negative.yaml", D(3, 19, "'G_Na' must be ≥ 0", "a non-negative conductance")),
    case("ehi_below_elo.yaml", D(3, 46, "E_hi (-60 mV) must be above E_lo (-40 mV)", "E_hi > E_lo")),
    case("both_esyn_de.yaml", D(3, 28, "give either 'E_syn' or 'dE', not both", "'E_syn' (absolute)")),
    case(
        "thresholds_absolute_and_relative.yaml",
        D(3, 59, "thresholds are given both absolute and relative", "either E_lo and E_hi, or lo and R"),
    ),
    case("missing_reversal.yaml", D(8, 5, "synapse has no reversal potential", "'E_syn' or 'dE'")),
    case("simulation_dt_negative.yaml", D(2, 18, "'dt' must be > 0", "a positive time")),
    case(
        "nap_tau_h_max_negative.yaml", D(3, 38, "'tau_h_max' must be > 0", "a positive time such as '300 ms'")
    ),
    case("nap_k_m_zero.yaml", D(3, 32, "'K_m' must be > 0", "a positive number")),
    case("nap_k_h_negative.yaml", D(3, 32, "'K_h' must be > 0", "a positive number")),
    case(
        "synapse_r_negative.yaml",
        D(3, 38, "'R' must be > 0, found -20 mV", "a positive range such as '20 mV'"),
    ),
    case("g_max_negative.yaml", D(8, 40, "g_max must be ≥ 0, found -0.2 µS", "a non-negative conductance")),
    case(
        "nap_absolute_and_relative.yaml",
        D(3, 49, "give either 'E_Na' or 'dE_Na', not both", "'E_Na' (absolute)"),
    ),
    # --- references -------------------------------------------------------------------------
    case(
        "unknown_neuron_type.yaml",
        D(5, 13, "unknown neuron type 'motr' (did you mean 'motor'?)", "known: motor, nonspiking"),
    ),
    case(
        "unknown_synapse_type.yaml",
        D(8, 28, "unknown synapse type 'excit' (did you mean 'excite'?)", "excite"),
    ),
    case(
        "unknown_neuron_in_synapse.yaml",
        D(8, 12, "unknown neuron 'alpah' (did you mean 'alpha'?)", "a neuron"),
    ),
    case("instance_as_neuron.yaml", D(15, 12, "'r' is an instance, not a neuron", "a neuron, group")),
    case("unknown_port.yaml", D(15, 12, "has no port 'ot' (did you mean 'out'?)", "one of its ports: out")),
    case(
        "port_dir_mismatch.yaml",
        D(17, 12, "port 'r.inp' is an input port, used as an output", "'out' or 'inout'"),
    ),
    case("unknown_sub_instance.yaml", D(15, 12, "instance 'o' has no sub-instance 'j'", "instance.sub.port")),
    case("bad_neuron_ref.yaml", D(5, 21, "index [3] is out of range for 'a' (2 neurons)", "indices 0..1")),
    case("extends_cycle.yaml", D(3, 3, "type 'x' extends itself", "without cycles")),
    # --- templates and parameters -----------------------------------------------------------
    case(
        "unknown_template.yaml", D(7, 17, "unknown template 'rely' (did you mean 'relay'?)", "known: relay")
    ),
    case("missing_template_param.yaml", D(9, 3, "needs a value for parameter 'k'", "params: {k: ...}")),
    case(
        "unknown_template_param.yaml",
        D(9, 33, "has no parameter 'gian' (did you mean 'gain'?)", "one of: gain"),
    ),
    case(
        "param_wrong_dimension.yaml",
        D(9, 37, "parameter 'E' must be a voltage like its default '-60 mV', found a current", "voltage"),
    ),
    case(
        "param_out_of_range.yaml",
        D(9, 36, "parameter 'k' = 1.5 is out of range", "≤ 0.9"),
    ),
    case(
        "param_bound_dimension.yaml",
        D(5, 20, "parameter 'k': its min '1 mV' has another dimension", "a number or a quantity"),
    ),
    case(
        "param_cycle.yaml",
        D(5, 10, "parameter 'a' depends on itself through other parameters", "no cycles"),
        D(6, 10, "parameter 'b' depends on itself through other parameters", "no cycles"),
    ),
    case(
        "rule_positional_argument.yaml",
        D(3, 31, "transmission() takes keyword arguments only, e.g. transmission(k=1)", "a conductance"),
    ),
    case(
        "template_recursion.yaml",
        D(7, 25, "template 't' instantiates itself", "without cycles"),
    ),
    case(
        "bad_param_default.yaml",
        D(3, 10, "missing operator before '0mV'", "a quantity"),
    ),
    # --- rules ------------------------------------------------------------------------------
    case(
        "rule_impossible.yaml",
        D(3, 36, "gain k=9 needs dE > k·R = 180 mV, found dE = 100 mV", "a conductance"),
    ),
    case("rule_unknown_argument.yaml", D(3, 36, "has no argument 'kk' (did you mean 'k'?)", "a conductance")),
    # --- synapse statements and patterns ----------------------------------------------------
    case(
        "duplicate_synapse.yaml",
        D(9, 5, "duplicate synapse of type 'exc' from 'a' to 'b' (also defined at", "one synapse per pair"),
    ),
    case(
        "pattern_two_kinds.yaml",
        D(8, 42, "a pattern needs exactly one kind, found 2 (pairs, random)", "one of one_to_one"),
    ),
    # pair indices beyond int64 are reported at the first offending pair, not by an overflow
    case(
        "pairs_index_huge.yaml",
        # one statement per bound (±2^62 for pre and post), each reported at its own pair; 2^63 too
        D(8, 59, "connection index out of range (groups have 2 and 2 neurons)", "pre in 0..1, post in 0..1"),
        D(9, 59, "connection index out of range (groups have 2 and 2 neurons)", "pre in 0..1, post in 0..1"),
        D(10, 51, "connection index out of range (groups have 2 and 2 neurons)", "pre in 0..1, post in 0..1"),
        D(11, 51, "connection index out of range (groups have 2 and 2 neurons)", "pre in 0..1, post in 0..1"),
        D(12, 51, "connection index out of range (groups have 2 and 2 neurons)", "pre in 0..1, post in 0..1"),
    ),
    # within one group without allow_self a neuron cannot be its own input: 3 - 1 = 2 available
    case("fan_in_self.yaml", D(7, 60, "fan_in 3 exceeds the 2 available presynaptic neurons", "fan_in ≤ 2")),
    case(
        "pairs_out_of_range.yaml",
        D(8, 42, "connection index out of range (groups have 2 and 3 neurons)", "pre in 0..1, post in 0..2"),
    ),
    case(
        "connection_file_fractional.yaml",
        D(8, 49, "connection indices must be integers", "integer pre and post indices"),
    ),
    case("group_without_pattern.yaml", D(8, 5, "needs a connection pattern", "pattern: one_to_one")),
    case(
        "one_to_one_mismatch.yaml",
        D(8, 42, "one_to_one needs groups of equal size, found 3 and 4", "equal sizes"),
    ),
    case(
        "fan_in_value.yaml",
        D(12, 24, "fan_in 5 exceeds the 3 available presynaptic neurons", "fan_in ≤ 3"),
    ),
    case(
        "connection_file_missing.yaml",
        D(8, 49, "connection file 'conn_missing.csv' not found", "a .npy or .csv"),
    ),
    # --- imports ----------------------------------------------------------------------------
    case(
        "cycle_a.yaml",
        D(3, 5, "import cycle: ", "imports that form no cycle", file="cycle_b.yaml"),
    ),
    case("missing_import.yaml", D(3, 5, "imported file 'no_such_file.yaml' not found", "a path relative")),
    case(
        "conflicting_imports.yaml",
        D(3, 3, "neuron type 'nrn' is defined differently in two places", "identical", file="_lib_two.yaml"),
    ),
    case(
        "error_in_imported_file.yaml",
        D(3, 20, "unknown key 'bogus'", "one of: extends", file="_alias_lib.yaml"),
    ),
    # --- I/O --------------------------------------------------------------------------------
    case(
        "record_no_match.yaml",
        D(4, 10, "record pattern 'alhpa' matches no neuron (did you mean 'alpha'?)", "glob"),
    ),
    case(
        "stimulus_unknown_input.yaml", D(7, 13, "unknown input 'drvie' (did you mean 'drive'?)", "an input")
    ),
    case("stimulus_missing_key.yaml", D(7, 5, "a pulse stimulus needs width", "keys value, start, width")),
    case(
        "stim_slope_unit.yaml",
        D(7, 45, "unknown name 'qq'", "a slope such as '0.01 nA/ms'"),
    ),
    case(
        "stimulus_csv_missing.yaml",
        D(7, 37, "cannot read stimulus file", "a CSV file with a header row"),
    ),
    # --- several errors at once -------------------------------------------------------------
    case(
        "multi_validation.yaml",
        D(3, 18, "unknown key 'colour'", "one of: type, count"),
        D(4, 14, "'neurons.b.count': found 'many'", "an integer"),
        D(6, 5, "missing required key 'type'", "a 'type' entry"),
    ),
    case(
        "multi_elaboration.yaml",
        D(3, 10, "'C' must be > 0, found -5 nF", "a positive capacitance"),
        D(4, 13, "'E_r' must be a voltage, found a conductance", "a voltage"),
        D(5, 15, "unknown unit 'uSS'; did you mean 'uS'?", "a conductance"),
        D(6, 10, "record pattern 'nothing*' matches no neuron", "glob"),
    ),
]


def _diagnostics(path: Path) -> list[Diagnostic]:
    with pytest.raises(SNSError) as info:
        elaborate(str(path))
    return info.value.diagnostics


def _show(diags: list[Diagnostic]) -> str:
    return "\n".join(f"  {d}" for d in diags)


@pytest.mark.parametrize(("name", "want"), CASES)
def test_bad_input(name: str, want: tuple[D, ...]) -> None:
    path = BAD / name
    got = _diagnostics(path)
    assert len(got) == len(want), f"expected {len(want)} diagnostic(s), got:\n{_show(got)}"
    for w in want:
        file = w.file or name
        match = [
            d
            for d in got
            if d.loc is not None
            and Path(d.loc.file).name == file
            and (d.loc.line, d.loc.col) == (w.line, w.col)
            and w.message in d.message
        ]
        assert match, f"no diagnostic {file}:{w.line}:{w.col} containing {w.message!r}; got:\n{_show(got)}"
        if w.exact:
            assert match[0].expected == w.expected, f"expected-part {match[0].expected!r} != {w.expected!r}"
        else:
            assert w.expected in match[0].expected, (
                f"expected-part {match[0].expected!r} lacks {w.expected!r}"
            )
    for d in got:
        assert d.loc is not None and d.loc.line >= 1 and d.loc.col >= 1, d
        assert d.expected, f"diagnostic without an 'expected' part: {d}"


def test_corpus_is_large_enough() -> None:
    files = [p for p in BAD.glob("*.yaml") if not p.name.startswith("_") and p.name != "cycle_b.yaml"]
    # the exact size of the corpus: adding a file without a case (or the reverse) fails below, and
    # losing files fails here; update the number when a case is added
    assert len(files) == len(CASES) == 78
    listed = {c.values[0] for c in CASES}  # type: ignore[attr-defined]
    assert {p.name for p in files} == listed, "every corpus file has a case and every case a file"


def test_parameters_may_refer_forward(tmp_path: Path) -> None:
    """Not a cycle: a needs b, b needs c, defined in that order. By hand: c = 3 mV, b = c + 1 mV =
    4 mV, a = 2·b = 8 mV, so E_r = -60 mV + a = -52 mV."""
    f = tmp_path / "forward.yaml"
    f.write_text(
        "version: 1\ntemplates:\n  t:\n    params:\n"
        '      a: {default: "2 * b"}\n      b: {default: "c + 1 mV"}\n      c: {default: "3 mV"}\n'
        '    neurons:\n      x: {E_r: "-60 mV + a"}\ninstances:\n  i: {template: t}\n'
    )
    g = elaborate(str(f))
    assert list(g.neurons["E_r"]) == [-52.0]


def test_neuron_limit_is_inclusive(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SNS_MAX_NEURONS = 3: a network of exactly 3 neurons elaborates, one of 4 is refused."""
    monkeypatch.setenv("SNS_MAX_NEURONS", "3")
    ok, big = tmp_path / "three.yaml", tmp_path / "four.yaml"
    ok.write_text("version: 1\nneurons:\n  a: {count: 2}\n  b: {}\n")
    big.write_text("version: 1\nneurons:\n  a: {count: 2}\n  b: {count: 2}\n")
    assert elaborate(str(ok)).n_neurons == 3
    (d,) = _diagnostics(big)
    assert "4 neurons exceeds the limit of 3" in d.message and "SNS_MAX_NEURONS" in d.expected


def test_instance_limit_is_inclusive(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SNS_MAX_INSTANCES = 2: two instances elaborate, three are refused."""
    monkeypatch.setenv("SNS_MAX_INSTANCES", "2")
    head = "version: 1\ntemplates:\n  t: {neurons: {x: {}}}\ninstances:\n"
    two, three = tmp_path / "two.yaml", tmp_path / "three.yaml"
    two.write_text(head + "  p: {template: t}\n  q: {template: t}\n")
    three.write_text(head + "  p: {template: t}\n  q: {template: t}\n  r: {template: t}\n")
    assert elaborate(str(two)).n_neurons == 2
    (d,) = _diagnostics(three)
    assert "3 instances exceeds the limit of 2" in d.message and "SNS_MAX_INSTANCES" in d.expected


def test_connection_file_with_conductances(tmp_path: Path) -> None:
    """A float (n, 3) .npy file: integral indices and a conductance per pair. By hand: a = neurons
    0-1, b = 2-3; pair (0, 1) is a[0] -> b[1] = 0 -> 3 with 0.25 µS, (1, 0) is 1 -> 2 with 0.5 µS."""
    import numpy as np

    np.save(tmp_path / "conn.npy", np.array([[0.0, 1.0, 0.25], [1.0, 0.0, 0.5]]))
    f = tmp_path / "net.yaml"
    f.write_text(
        (BAD / "connection_file_fractional.yaml").read_text().replace("conn_fractional.npy", "conn.npy")
    )
    g = elaborate(str(f))
    assert (list(g.pre), list(g.post), list(g.syn["g_max"])) == ([0, 1], [3, 2], [0.25, 0.5])


def test_statement_g_max_sees_the_template_parameters(tmp_path: Path) -> None:
    """A g_max written on a synapse statement inside a template is evaluated with the instance's
    parameters, even when the synapse type is a file-level one: gain = 2, g = 2·0.1 µS = 0.2 µS."""
    f = tmp_path / "stmt.yaml"
    f.write_text(
        'version: 1\nsynapse_types:\n  exc: {dE: "100 mV", g_max: "0.1 uS"}\ntemplates:\n  t:\n'
        "    params:\n      gain: {default: 3}\n    neurons: {x: {}, y: {}}\n    synapses:\n"
        '      - {from: x, to: y, type: exc, g_max: "gain * 0.1 uS"}\n'
        "instances:\n  i: {template: t, params: {gain: 2}}\n"
    )
    assert list(elaborate(str(f)).syn["g_max"]) == pytest.approx([0.2])


def test_import_cycle_names_both_files() -> None:
    (d,) = _diagnostics(BAD / "cycle_a.yaml")
    assert re.search(r"cycle_a\.yaml -> \S*cycle_b\.yaml -> \S*cycle_a\.yaml", d.message), d.message
    assert any("cycle_a.yaml:3:5" in n for n in d.notes), d.notes


def test_duplicate_synapse_names_both_places() -> None:
    (d,) = _diagnostics(BAD / "duplicate_synapse.yaml")
    assert d.loc is not None and (d.loc.line, d.loc.col) == (9, 5)
    assert "duplicate_synapse.yaml:8:5" in d.message


def test_conflicting_definitions_name_both_places() -> None:
    (d,) = _diagnostics(BAD / "conflicting_imports.yaml")
    notes = " ".join(d.notes)
    assert "_lib_one.yaml:3:3" in notes and "conflicting_imports.yaml:4:5" in notes


def test_python_tag_constructs_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    f = tmp_path / "evil.yaml"
    f.write_text(f'version: 1\ndoc: !!python/object/apply:os.system ["touch {marker}"]\n')
    with pytest.raises(SNSError) as info:
        elaborate(str(f))
    assert not marker.exists()
    (d,) = info.value.diagnostics
    assert d.loc is not None and (d.loc.line, d.loc.col) == (2, 6)
    assert "is not allowed" in d.message


def test_missing_root_file(tmp_path: Path) -> None:
    (d,) = _diagnostics(tmp_path / "nope.yaml")
    assert "file not found" in d.message and d.expected


# --- the command line ----------------------------------------------------------------------
CLI_CASES = [
    ("yaml_syntax.yaml", 4, 4),
    ("unknown_top_key.yaml", 2, 1),
    ("unknown_unit.yaml", 3, 13),
    ("python_tag.yaml", 2, 6),
    ("duplicate_synapse.yaml", 9, 5),
]


@pytest.mark.parametrize(("name", "line", "col"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_validate(name: str, line: int, col: int, capsys: pytest.CaptureFixture[str]) -> None:
    path = str(BAD / name)
    assert main(["validate", path]) == 2
    out, err = capsys.readouterr()
    assert f"{path}:{line}:{col}: " in err
    assert "; expected " in err
    assert "Traceback" not in err and "Traceback" not in out


def test_cli_reports_all_errors(capsys: pytest.CaptureFixture[str]) -> None:
    path = str(BAD / "multi_elaboration.yaml")
    assert main(["validate", path]) == 2
    _, err = capsys.readouterr()
    assert len(re.findall(rf"^{re.escape(path)}:\d+:\d+: ", err, re.M)) == 4
    assert err.rstrip().endswith("4 errors")


def test_cli_no_traceback_on_nap_conflict(capsys: pytest.CaptureFixture[str]) -> None:
    path = str(BAD / "nap_absolute_and_relative.yaml")
    assert main(["validate", path]) == 2
    _, err = capsys.readouterr()
    assert f"{path}:3:" in err


# --- the examples in docs/language.md --------------------------------------------------------
def _doc_examples() -> list[tuple[int, str]]:
    if not DOC.exists():
        return []
    text = DOC.read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"^```yaml\n(# check[^\n]*\n.*?)^```", text, re.M | re.S):
        out.append((text[: m.start()].count("\n") + 1, m.group(1)))
    return out


DOC_EXAMPLES = _doc_examples()


def test_doc_has_checked_examples() -> None:
    assert len(DOC_EXAMPLES) >= 10


@pytest.mark.parametrize(("line", "text"), DOC_EXAMPLES, ids=[f"line{n}" for n, _ in DOC_EXAMPLES])
def test_doc_example_validates(line: int, text: str, tmp_path: Path) -> None:
    """A ```yaml block whose first line is '# check' validates; '# check: file NAME' only writes
    NAME (for imports of a later block); '# check: error TEXT' must fail with TEXT."""
    for _, other in DOC_EXAMPLES:  # files the examples import
        head = other.splitlines()[0]
        if head.startswith("# check: file "):
            (tmp_path / head.removeprefix("# check: file ").strip()).write_text(other)
    head = text.splitlines()[0]
    if head.startswith("# check: file "):
        # a library file for later examples: it must itself validate, and some example must import it
        name = head.removeprefix("# check: file ").strip()
        try:
            elaborate(str(tmp_path / name))
        except SNSError as exc:
            pytest.fail(f"docs/language.md line {line}: library file {name} does not validate:\n{exc}")
        importers = [
            t
            for _, t in DOC_EXAMPLES
            if t is not text and re.search(rf"^\s*-\s*(\{{path:\s*)?{re.escape(name)}", t, re.M)
        ]
        assert importers, f"docs/language.md line {line}: no example imports {name}"
        return
    f = tmp_path / "example.yaml"
    f.write_text(text)
    if head.startswith("# check: error "):
        want = head.removeprefix("# check: error ").strip()
        with pytest.raises(SNSError) as info:
            elaborate(str(f))
        assert want in str(info.value), str(info.value)
        return
    try:
        elaborate(str(f))
    except SNSError as exc:
        pytest.fail(f"docs/language.md line {line}: example does not validate:\n{exc}")


def test_cli_stim_wrong_dimension(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    f = tmp_path / "net.yaml"
    f.write_text("version: 1\nneurons:\n  a: {}\ninputs:\n  drive: {targets: [a]}\n")
    out = str(tmp_path / "o.npz")
    assert main(["run", str(f), "--duration", "1ms", "--out", out, "--stim", "drive:step:value=2mV"]) == 2
    _, err = capsys.readouterr()
    assert "--stim:1:" in err and "Traceback" not in err
    assert "expected a number" in err or "expected a current" in err, err
