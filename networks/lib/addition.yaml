# yaml-language-server: $schema=../../sns.schema.json
# Addition (docs/equations.md §2.4): U_out ≈ k1·U_a + k2·U_b (sub-additive: shared denominator).
version: 1
doc: Functional-subnetwork library - addition.
templates:
  addition:
    doc: >-
      Two transmission synapses of gains k1, k2 onto one neuron. Each is exact alone at U = R; both
      share the denominator G_m + Σ g·a, so the sum is sub-additive (large dE keeps it near linear).
    params:
      k1: {default: 1, doc: "Gain of input a.", min: 0.01, max: 5}
      k2: {default: 1, doc: "Gain of input b.", min: 0.01, max: 5}
      dE: {default: "220 mV", doc: "Excitatory reversal relative to rest."}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      add_a: {dE: dE, g_max: "addition(k=k1)"}
      add_b: {dE: dE, g_max: "addition(k=k2)"}
    neurons:
      a: {type: nrn}
      b: {type: nrn}
      sum: {type: nrn}
    synapses:
      - {from: a, to: sum, type: add_a}
      - {from: b, to: sum, type: add_b}
    ports:
      a: {dir: in, neuron: a, doc: "First summand."}
      b: {dir: in, neuron: b, doc: "Second summand."}
      out: {dir: out, neuron: sum, doc: "k1·U_a + k2·U_b (sub-additive)."}
