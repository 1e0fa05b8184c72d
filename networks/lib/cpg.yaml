# yaml-language-server: $schema=../../sns.schema.json
# Half-centre CPG with persistent sodium (docs/equations.md §1.5) and a descending drive.
version: 1
doc: Functional-subnetwork library - half-centre CPG (oscillator for delta > 0, latch for delta < 0).
templates:
  half_center:
    doc: >-
      Two NaP neurons inhibit each other. G_Na = G_m·R/(m∞(R)·h∞(R)·(dE_Na − R)) puts a free neuron
      at U = R (rule nap_rest_at_R); g_syn follows from δ, the equilibrium of the inhibited neuron
      (rule cpg_g_syn): δ > 0 oscillates (period falls as δ grows), δ < 0 latches. The 'drive'
      neuron excites both half-centres (a descending speed command raises the effective δ). A brief
      excitatory pulse into the silent side (or inhibition of the active side) switches the phase.
    params:
      delta: {default: "0.1 mV", doc: "Bifurcation parameter: U of the inhibited neuron (> 0 oscillator, < 0 latch)."}
      tau_h_max: {default: "300 ms", doc: "Maximal NaP inactivation time constant (period ∝ τ_h,max)."}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
      R: {default: "20 mV"}
      dE_syn: {default: "-40 mV", doc: "Mutual-inhibition reversal relative to rest."}
      dE_Na: {default: "110 mV"}
      S_m: {default: "0.05 /mV"}
      dE_m: {default: "20 mV", doc: "Half-activation of m relative to rest (SNS-Toolbox: R)."}
      S_h: {default: "-0.05 /mV"}
      dE_h: {default: "0 mV"}
      g_drive: {default: "0.05 uS", doc: "Descending-drive synapse onto each half-centre."}
      dE_drive: {default: "220 mV"}
    neuron_types:
      hc:
        C: C
        G_m: G_m
        E_r: "-60 mV"
        R: R
        nap:
          G_Na: "nap_rest_at_R()"
          dE_Na: dE_Na
          S_m: S_m
          dE_m: dE_m
          S_h: S_h
          dE_h: dE_h
          tau_h_max: tau_h_max
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      inhibit: {dE: dE_syn, g_max: "cpg_g_syn(delta=delta)"}
      excite: {dE: dE_drive, g_max: g_drive}
    neurons:
      left: {type: hc, V0: "-60 mV + R", doc: "Half-centre A (starts active)."}
      right: {type: hc, doc: "Half-centre B."}
      drive: {type: nrn, doc: "Descending drive (U in [0, R])."}
    synapses:
      - {from: left, to: right, type: inhibit}
      - {from: right, to: left, type: inhibit}
      - {from: drive, to: left, type: excite}
      - {from: drive, to: right, type: excite}
    ports:
      drive: {dir: in, neuron: drive, doc: "Descending drive."}
      left: {dir: inout, neuron: left, doc: "Half-centre A: output, and phase-switching input."}
      right: {dir: inout, neuron: right, doc: "Half-centre B: output, and phase-switching input."}
