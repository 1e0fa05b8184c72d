# yaml-language-server: $schema=../../sns.schema.json
# Two-neuron mutual-inhibition integrator with a reset input (docs/equations.md §2.8).
version: 1
doc: Functional-subnetwork library - integrator.
templates:
  integrator:
    doc: >-
      Two identical neurons with tonic I = R·G_m inhibit each other with g = −R·G_m/dE. The line
      F = R − U1 − U2 + U1·U2/dE = 0 is an attractor on which D = U1 − U2 integrates exactly:
      dD/dt = (I_inc − I_dec)/C. D spans [−R, R]; integration stops at the ends. 'reset' (at R)
      clamps both neurons to the symmetric point U_mid = dE + sqrt(dE² − dE·R) of the line (D = 0),
      which is an equilibrium of the unclamped pair, so the reset leaves D = 0 held.
    params:
      C: {default: "5 nF", doc: "Capacitance of each side: dD/dt = I/C (integrator_capacitance(k_i) gives C from a gain)."}
      dE: {default: "-40 mV", doc: "Mutual-inhibition reversal relative to rest (< 0)."}
      R: {default: "20 mV"}
      G_m: {default: "1 uS"}
      g_reset: {default: "10 uS", doc: "Reset clamp conductance (τ_reset ≈ C/(G_m + g_reset))."}
    neuron_types:
      side: {C: C, G_m: G_m, E_r: "-60 mV", R: R, I_bias: "R*G_m"}
      nrn: {C: "5 nF", G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      mutual: {dE: dE, g_max: "integrator()"}
      clamp: {dE: "integrator_mid(R=R, dE=dE)", g_max: g_reset}
    neurons:
      u1: {type: side, V0: "-60 mV + integrator_mid(R=R, dE=dE)", doc: "Positive side (D = U1 − U2)."}
      u2: {type: side, V0: "-60 mV + integrator_mid(R=R, dE=dE)", doc: "Negative side."}
      rst: {type: nrn, doc: "Reset neuron: at U = R it holds D at 0."}
    synapses:
      - {from: u1, to: u2, type: mutual}
      - {from: u2, to: u1, type: mutual}
      - {from: rst, to: u1, type: clamp}
      - {from: rst, to: u2, type: clamp}
    ports:
      inc: {dir: in, neuron: u1, doc: "Current (or excitatory synapses) here raises D."}
      dec: {dir: in, neuron: u2, doc: "Current here lowers D."}
      reset: {dir: in, neuron: rst, doc: "Drive to R to reset D to 0."}
      pos: {dir: out, neuron: u1, doc: "U1 (above U_mid when D > 0)."}
      neg: {dir: out, neuron: u2, doc: "U2 (above U_mid when D < 0)."}
