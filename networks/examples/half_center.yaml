# yaml-language-server: $schema=../../sns.schema.json
# A half-centre oscillator: two persistent-sodium neurons that inhibit each other
# (docs/equations.md §1.5). G_Na puts a free neuron at U = R; the inhibitory g_syn follows from
# the bifurcation parameter delta: delta > 0 oscillates, delta < 0 latches.
version: 1
doc: Half-centre CPG with persistent sodium, delta = 0.1 mV (period about 1.1 s).
params:
  delta: "0.1 mV"
templates:
  half_center:
    doc: Two mutually inhibiting NaP neurons; an oscillator for delta > 0, a latch for delta < 0.
    params:
      delta: {default: "0.1 mV", doc: "Equilibrium of the inhibited neuron relative to rest."}
      tau_h_max: {default: "300 ms", doc: "Maximal NaP inactivation time constant."}
      C: {default: "5 nF"}
      R: {default: "20 mV"}
    neuron_types:
      hc:
        C: C
        G_m: "1 uS"
        E_r: "-60 mV"
        R: R
        nap:
          G_Na: "nap_rest_at_R()"
          dE_Na: "110 mV"
          S_m: "0.05 /mV"
          dE_m: R
          S_h: "-0.05 /mV"
          dE_h: "0 mV"
          tau_h_max: tau_h_max
    synapse_types:
      inhibit: {dE: "-40 mV", g_max: "cpg_g_syn(delta=delta)"}
    neurons:
      left: {type: hc, V0: "-45 mV"}
      right: {type: hc}
    synapses:
      - {from: left, to: right, type: inhibit}
      - {from: right, to: left, type: inhibit}
    ports:
      left: left
      right: right
instances:
  hc: {template: half_center, params: {delta: delta}}
inputs:
  kick: {targets: [hc.left], scale: "1 nA"}
record: ["hc.*"]
simulation: {dt: "0.1 ms", duration: "5 s"}
