# yaml-language-server: $schema=../../sns.schema.json
# Division (docs/equations.md §2.7).
version: 1
doc: Functional-subnetwork library - division.
templates:
  division:
    doc: >-
      U_out = g1·a1·dE1/(G_m + g1·a1 + g2·a2) ≈ k·U_a/(1 + (g2/(G_m + g1))·U_b/R). The numerator is a
      transmission synapse (gain k); the denominator a dE = 0 synapse with
      g2 = (G_m + g1)(1/c − 1) (rule division_denominator), so the output scales by exactly c when
      U_b goes from 0 to R with U_a = R (the plain modulation rule would give 0.67 for c = 0.5).
    params:
      k: {default: 1, doc: "Numerator gain at U_a = R.", min: 0.01, max: 5}
      c: {default: 0.5, doc: "Output ratio at U_b = R (U_a = R).", min: 0.001, max: 0.999}
      dE: {default: "220 mV"}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      numerator: {dE: dE, g_max: "division_numerator(k=k)"}
      denominator: {dE: "0 mV", g_max: "division_denominator(c=c, g_num=transmission(k=k, R=R, dE=dE, G_m=G_m))"}
    neurons:
      a: {type: nrn, doc: "Numerator."}
      b: {type: nrn, doc: "Denominator."}
      quot: {type: nrn, doc: "Quotient."}
    synapses:
      - {from: a, to: quot, type: numerator}
      - {from: b, to: quot, type: denominator}
    ports:
      a: {dir: in, neuron: a}
      b: {dir: in, neuron: b}
      out: {dir: out, neuron: quot}
