version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: exc, g_max: "-0.2 uS"}
