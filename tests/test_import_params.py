"""imports: [{path, params: true}]: an imported file's top-level params shared with the importer."""

from __future__ import annotations

import pytest

import sns_compiler as sns
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import SNSError


def _files(tmp_path, gains="k_a: 0.5\n  g_b: \"0.2 uS\"", own="k2: \"k_a / 2\"", share=True):
    (tmp_path / "gains.yaml").write_text(f"version: 1\nparams:\n  {gains}\n")
    imp = "{path: gains.yaml, params: true}" if share else "gains.yaml"
    (tmp_path / "main.yaml").write_text(f"""version: 1
imports: [{imp}]
params:
  {own}
neurons:
  a: {{C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}}
  b: {{C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}}
  c: {{C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}}
synapse_types:
  s1: {{dE: "160 mV", g_max: g_b}}
  s2: {{dE: "160 mV", g_max: "transmission(k=k2)"}}
synapses:
  - {{from: a, to: b, type: s1}}
  - {{from: a, to: c, type: s2}}
""")
    return tmp_path / "main.yaml"


def _g(net, post):
    i = net.neuron_index(post)
    return float(net.syn_w[0, net.indptr[i]])


def test_imported_params_are_visible_and_overridable(tmp_path):
    f = _files(tmp_path)
    net = sns.compile_graph(elaborate(f))
    assert _g(net, "b") == pytest.approx(0.2)
    # transmission(k) with R = 20 mV, ΔE = 160 mV, G_m = 1 µS: g = k·R·G_m/(ΔE − k·R); k = 0.25
    assert _g(net, "c") == pytest.approx(0.25 * 20 / (160 - 0.25 * 20))
    net2 = sns.compile_graph(elaborate(f, {"k_a": "0.8", "g_b": "0.3 uS"}))
    assert _g(net2, "b") == pytest.approx(0.3)
    assert _g(net2, "c") == pytest.approx(0.4 * 20 / (160 - 0.4 * 20))  # the default follows k_a


def test_without_params_true_they_stay_private(tmp_path):
    with pytest.raises(SNSError, match="k_a"):
        elaborate(_files(tmp_path, share=False))


def test_override_of_another_dimension_is_an_error_at_the_command_line(tmp_path):
    with pytest.raises(SNSError) as ei:
        elaborate(_files(tmp_path), {"g_b": "3 mV"})
    d = ei.value.diagnostics[0]
    assert d.loc.file == "--param" and "must be a conductance" in d.message


def test_name_defined_twice_is_an_error(tmp_path):
    with pytest.raises(SNSError) as ei:
        elaborate(_files(tmp_path, own="k_a: 0.7\n  k2: 0.1"))
    d = ei.value.diagnostics[0]
    assert "parameter 'k_a' is also imported from" in d.message and d.loc.line == 4
