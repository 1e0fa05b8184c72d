"""One rule for a value's parameter scope (issue 14 item 3): a value sees the parameters of the
body it is written in -- a statement field its instance's, a template-local type its instance's,
a type at the top of a file that file's, through any ``extends`` chain."""

from __future__ import annotations

from pathlib import Path

import pytest

from sns_compiler.elaborate import elaborate

TYPES = """version: 1
params: {c0: "7 nF", g: "0.3 uS"}
neuron_types:
  base: {C: "c0"}
synapse_types:
  imported: {dE: "100 mV", g_max: "g"}
"""

MAIN = """version: 1
imports: [types.yaml]
params: {g: "0.1 uS"}
synapse_types:
  exc: {dE: "100 mV", g_max: "g"}
templates:
  t:
    params: {g: {default: "0.5 uS"}, c1: {default: "3 nF"}}
    neuron_types:
      child: {extends: base, G_m: "2 uS"}
      local: {C: "c1"}
    synapse_types:
      mine: {dE: "100 mV", g_max: "g"}
    neurons:
      x: {type: child}
      y: {type: local}
      z: {C: "c1 + 1 nF"}
    synapses:
      - {from: x, to: y, type: exc}
      - {from: y, to: x, type: exc, g_max: "2 * g"}
      - {from: x, to: z, type: mine}
      - {from: z, to: x, type: imported}
instances:
  i: {template: t, params: {g: "0.25 uS"}}
"""


@pytest.fixture()
def graph(tmp_path: Path):
    (tmp_path / "types.yaml").write_text(TYPES)
    (tmp_path / "main.yaml").write_text(MAIN)
    return elaborate(tmp_path / "main.yaml")


def test_neuron_fields_see_the_body_they_are_written_in(graph):
    idx = graph.index()
    C, G = graph.neurons["C"], graph.neurons["G_m"]
    # base's C is written in types.yaml: its c0 (the instance has no c0)
    assert C[idx["i.x"]] == 7.0 and G[idx["i.x"]] == 2.0
    # a template-local type and a statement field: the instance's c1
    assert C[idx["i.y"]] == 3.0 and C[idx["i.z"]] == 4.0


def test_synapse_fields_see_the_body_they_are_written_in(graph):
    idx = graph.index()
    g = {
        (graph.names[a], graph.names[b]): v
        for a, b, v in zip(graph.pre.tolist(), graph.post.tolist(), graph.syn["g_max"].tolist(), strict=True)
    }
    assert idx["i.x"] >= 0
    assert g[("i.x", "i.y")] == pytest.approx(0.1)  # exc: main.yaml's g, not the instance's
    assert g[("i.y", "i.x")] == pytest.approx(0.5)  # the statement's 2 * g: the instance's g
    assert g[("i.x", "i.z")] == pytest.approx(0.25)  # a template-local type: the instance's g
    assert g[("i.z", "i.x")] == pytest.approx(0.3)  # imported: types.yaml's g
