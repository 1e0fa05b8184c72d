version: 1
synapse_types:
  excite: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: excit}
