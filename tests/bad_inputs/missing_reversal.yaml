version: 1
synapse_types:
  exc: {g_max: "0.1 uS"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: exc}
