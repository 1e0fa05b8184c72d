# yaml-language-server: $schema=../../sns.schema.json
# Two neurons and one signal-transmission synapse of gain k = 1 (docs/equations.md §2.2):
# g = k·R·G_m/(ΔE − k·R) = 0.1 µS for R = 20 mV and ΔE = 220 mV.
version: 1
doc: "Signal transmission with gain 1: the postsynaptic neuron follows the presynaptic one."
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
synapse_types:
  transmit: {dE: "220 mV", g_max: "transmission(k=1)"}
neurons:
  pre: {type: nrn}
  post: {type: nrn}
synapses:
  - {from: pre, to: post, type: transmit}
inputs:
  drive: {targets: [pre], scale: "1 nA"}
stimuli:
  - {input: drive, kind: step, value: 20, start: "50 ms", stop: "250 ms"}
  - {input: drive, kind: step, value: 10, start: "250 ms"}
record: ["*"]
simulation: {dt: "0.1 ms", duration: "400 ms"}
