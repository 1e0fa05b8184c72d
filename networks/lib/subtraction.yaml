# yaml-language-server: $schema=../../sns.schema.json
# Subtraction (docs/equations.md §2.5): U_out ≈ [k·(U_plus − U_minus)]⁺; equal inputs cancel exactly.
version: 1
doc: Functional-subnetwork library - subtraction.
templates:
  subtraction:
    doc: >-
      An excitatory transmission synapse (gain k) from 'plus' and an inhibitory one from 'minus'
      with g_inh = −(g_exc·dE_exc + I_bias)/dE_inh, so that equal full-scale inputs cancel; then
      g_exc·dE_exc = −g_inh·dE_inh and any equal inputs cancel. The output is half-wave rectified
      in effect (U < 0 activates no synapse).
    params:
      k: {default: 1, doc: "Gain of the excitatory path at U_plus = R.", min: 0.01, max: 5}
      dE_exc: {default: "220 mV", doc: "Excitatory reversal relative to rest."}
      dE_inh: {default: "-40 mV", doc: "Inhibitory reversal relative to rest (< 0)."}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      exc: {dE: dE_exc, g_max: "transmission(k=k)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=k, R=R, dE=dE_exc, G_m=G_m), dE_exc=dE_exc)"}
    neurons:
      plus: {type: nrn}
      minus: {type: nrn}
      diff: {type: nrn}
    synapses:
      - {from: plus, to: diff, type: exc}
      - {from: minus, to: diff, type: inh}
    ports:
      plus: {dir: in, neuron: plus, doc: "Minuend."}
      minus: {dir: in, neuron: minus, doc: "Subtrahend."}
      out: {dir: out, neuron: diff, doc: "[k·(U_plus − U_minus)]⁺ (approximately; exact at the ends)."}
