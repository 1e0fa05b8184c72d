# yaml-language-server: $schema=../../sns.schema.json
# Modulation (divisive, shunting) (docs/equations.md §2.3): U_out = c·U_in when U_mod = R.
version: 1
doc: Functional-subnetwork library - modulation.
templates:
  modulation:
    doc: >-
      Divisive modulation: a dE = 0 (shunting) synapse of g = G_m(1/c − 1) from 'mod' scales a
      current-driven output by c when U_mod = R (exact for current drive; hyperbolic in U_mod).
    params:
      c: {default: 0.05, doc: "Ratio U_out(U_mod = R)/U_out(U_mod = 0), 0 < c < 1.", min: 0.001, max: 0.999}
      R: {default: "20 mV", doc: "Operating range."}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      shunt: {dE: "0 mV", g_max: "modulation(c=c)"}
    neurons:
      mod: {type: nrn, doc: "Modulating neuron."}
      post: {type: nrn, doc: "Modulated neuron: takes the signal as current and is the output."}
    synapses:
      - {from: mod, to: post, type: shunt}
    ports:
      in: {dir: in, neuron: post, doc: "Signal input (current into the modulated neuron)."}
      mod: {dir: in, neuron: mod, doc: "Modulating input (U_mod in [0, R])."}
      out: {dir: out, neuron: post, doc: "Output U_out = U_in·G_m/(G_m + g·U_mod/R)."}
