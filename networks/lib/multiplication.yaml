# yaml-language-server: $schema=../../sns.schema.json
# Multiplication by gating (docs/equations.md §2.6).
version: 1
doc: Functional-subnetwork library - multiplication (gating).
templates:
  multiplication:
    doc: >-
      U_out ≈ U_a·f(U_b), f rising from 0 (U_b = 0) to 1 (U_b = R), hyperbolic rather than linear.
      'b' shunts an interneuron held at R by a tonic R·G_m; the interneuron shunts the output,
      which receives 'a' through a k = 1 transmission synapse. Both shunts use dE = −1 mV and
      g = R·G_m/|dE| (rule shunt). The interneuron's tonic drive is what SNS-Toolbox's preset omits.
    params:
      dE_exc: {default: "220 mV"}
      dE_shunt: {default: "-1 mV", doc: "Shunting reversal relative to rest (−R < dE < 0)."}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      transmit: {dE: dE_exc, g_max: "transmission(k=1)"}
      shunt: {dE: dE_shunt, g_max: "shunt()"}
    neurons:
      a: {type: nrn, doc: "Multiplicand."}
      b: {type: nrn, doc: "Multiplier (gate)."}
      inter: {type: nrn, I_bias: "R*G_m", doc: "Tonic interneuron, at R when b is silent."}
      prod: {type: nrn, doc: "Product."}
    synapses:
      - {from: a, to: prod, type: transmit}
      - {from: b, to: inter, type: shunt}
      - {from: inter, to: prod, type: shunt}
    ports:
      a: {dir: in, neuron: a}
      b: {dir: in, neuron: b}
      out: {dir: out, neuron: prod, doc: "≈ U_a·U_b/R (exact at U_b = 0 and R up to a 0.1 mV floor)."}
