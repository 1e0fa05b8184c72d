"""Provenance and value-only changes (issue 14 item 5): apply_values gives arrays bit-identical to
compiling the files with the same parameters, on the values path when the structure cannot
change and by elaborating again when it can."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sns_compiler import compile_file
from sns_compiler.compiler import _ARRAYS, _GATE_ARRAYS, CompiledNetwork
from sns_compiler.errors import SNSError
from sns_compiler.provenance import apply_values

ROOT = Path(__file__).resolve().parents[1]
SIMROACH = ROOT / "networks" / "simroach2" / "simroach2.yaml"

SWEEP = """version: 1
params:
  g: {default: "0.1 uS"}
  gain: {default: 1}
  s: {default: 3}
  drive: {default: "2 nA"}
synapse_types:
  exc: {dE: "160 mV", g_max: "g"}
  tx: {dE: "220 mV", g_max: "transmission(k=gain)"}
templates:
  pool:
    params: {k: {default: 0.5}, seed: {default: 1}, tau: {default: "0 ms"}}
    neuron_types:
      pace: {nap: {G_Na: "nap_rest_at_R()", tau_m: "tau"}}
    neurons:
      n: {count: 6, I_bias: "k * 1 nA"}
      p: {type: pace}
    synapses:
      - {from: n, to: n, type: exc, pattern: {random: {fan_in: 2, seed: "seed"}}}
      - {from: p, to: n, type: tx}
    ports: {out: "n[0]"}
instances:
  a: {template: pool}
  b: {template: pool, params: {k: 0.25, seed: "s"}}
neurons:
  sink: {E_r: "-65 mV"}
synapses:
  - {from: a.out, to: sink, type: exc}
inputs:
  in: {targets: [sink], scale: "drive"}
"""


def _same(x: CompiledNetwork, y: CompiledNetwork) -> None:
    assert x.names == y.names and x.input_names == y.input_names
    for k in (*_ARRAYS, *_GATE_ARRAYS):
        a, b = getattr(x, k), getattr(y, k)
        assert a.dtype == b.dtype and a.shape == b.shape, k
        assert a.tobytes() == b.tobytes(), k  # bit-identical, NaN included
    assert x.meta == y.meta


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("prov") / "sweep.yaml"
    p.write_text(SWEEP)
    return p


@pytest.mark.parametrize(
    "change",
    [
        {"g": "0.3 uS"},
        {"gain": "0.5"},
        {"drive": "5 nA"},
        {"a.k": "0.75"},
        {"b.k": "1"},
        {"a.tau": "4 ms"},
        {"g": "0.2 uS", "b.k": 0.125, "drive": "3 nA"},
    ],
)
def test_value_changes_take_the_values_path_and_match_a_full_compile(sweep, change):
    net = compile_file(sweep)
    got = apply_values(net, change)
    assert got.provenance.how == "values"
    texts = {k: v if isinstance(v, str) else repr(float(v)) for k, v in change.items()}
    _same(got, compile_file(sweep, texts))
    # the original is untouched, and a second change starts from it
    _same(net, compile_file(sweep))
    _same(apply_values(net, {"g": "0.1 uS"}), net)


def test_a_changed_seed_elaborates_again(sweep):
    net = compile_file(sweep)
    got = apply_values(net, {"s": "4"})  # b's random wiring depends on s
    assert got.provenance.how == "elaborated" and "seed" in got.provenance.why
    _same(got, compile_file(sweep, {"s": "4"}))
    assert not np.array_equal(got.syn_pre, net.syn_pre)
    same = apply_values(net, {"s": "3"})  # the same seed: values only
    assert same.provenance.how == "values"
    _same(same, net)


def test_changes_accumulate_from_the_network_given(sweep):
    one = apply_values(compile_file(sweep), {"g": "0.2 uS"})
    two = apply_values(one, {"a.k": "2"})
    assert two.provenance.params == {"g": "0.2 uS", "a.k": "2"}
    _same(two, compile_file(sweep, {"g": "0.2 uS", "a.k": "2"}))


def test_a_bad_value_is_the_error_of_a_full_compile(sweep):
    net = compile_file(sweep)
    for change in ({"g": "2 mV"}, {"a.k": "x"}, {"nope": "1"}, {"c.k": "1"}, {"gain": "-1"}):
        with pytest.raises(SNSError) as fast:
            apply_values(net, change)
        with pytest.raises(SNSError) as full:
            compile_file(sweep, change)
        assert str(fast.value) == str(full.value), change
    _same(apply_values(net, {"g": "0.4 uS"}), compile_file(sweep, {"g": "0.4 uS"}))


def test_provenance_names_each_synapses_statement(sweep):
    net = compile_file(sweep)
    p = net.provenance
    assert len(p.syn_stmt) == net.n_synapses and len(p.csr_order) == net.n_synapses
    g = p.graph
    # syn_w column k holds graph synapse csr_order[k]
    np.testing.assert_array_equal(net.syn_w[0], g.syn["g_max"][p.csr_order])
    np.testing.assert_array_equal(net.syn_pre, g.pre[p.csr_order])
    # the synapse into 'sink' comes from the top-level statement on line 28 of the file
    post_of = np.repeat(np.arange(net.n_neurons), np.diff(net.indptr))
    k = int(np.flatnonzero(post_of == net.names.index("sink"))[0])
    assert p.statement_of(k).endswith(":28:5") and p.stmt_instances[p.syn_stmt[k]] == ""
    assert {p.stmt_instances[i] for i in p.syn_stmt} == {"", "a", "b"}
    assert p.instance_params["b"]["k"] == "0.25" and p.instance_params["b"]["seed"] == "3"


def test_a_loaded_or_forgotten_network_has_no_provenance(sweep, tmp_path):
    f = tmp_path / "n.snsc"
    net = compile_file(sweep)
    net.save(f)
    with pytest.raises(SNSError, match="no provenance"):
        apply_values(CompiledNetwork.load(f), {"g": "0.2 uS"})
    net.provenance.forget()
    assert net.provenance.statement_of(0).endswith(":28:5")  # the records stay (synapse 0: into sink)
    with pytest.raises(SNSError, match="no provenance"):
        apply_values(net, {"g": "0.2 uS"})


def test_concurrent_value_changes_do_not_mix(sweep):
    """apply_values rewrites the kept scopes in place; threads sharing one network are serialised."""
    from concurrent.futures import ThreadPoolExecutor

    net = compile_file(sweep)
    values = [f"{0.1 + 0.05 * i:.2f} uS" for i in range(8)]
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda v: apply_values(net, {"g": v}), values))
    for v, out in zip(values, got, strict=True):
        _same(out, compile_file(sweep, {"g": v}))


@pytest.mark.slow
def test_simroach2_root_and_instance_changes_are_bit_identical():
    net = compile_file(SIMROACH)
    for change in ({"pi_C": "3 nF"}, {"L1_ThC1_kP": "0.9"}, {"leg_L1.phase.cpg.delta": "-0.5 mV"}):
        got = apply_values(net, change)
        assert got.provenance.how == "values", got.provenance.why
        _same(got, compile_file(SIMROACH, change))


def test_an_instance_param_override_is_as_if_written_in_its_params(sweep, tmp_path):
    written = tmp_path / "written.yaml"
    written.write_text(SWEEP.replace('params: {k: 0.25, seed: "s"}', 'params: {k: 1, seed: "s"}'))
    a, b = compile_file(sweep, {"b.k": "1"}), compile_file(written)
    for k in (*_ARRAYS, *_GATE_ARRAYS):
        assert getattr(a, k).tobytes() == getattr(b, k).tobytes(), k
    assert compile_file(sweep).nrn.tobytes() != a.nrn.tobytes()  # the override changed I_bias
