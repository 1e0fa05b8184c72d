version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {count: 2}
  b: {count: 3}
synapses:
  - {from: a, to: b, type: exc, pattern: {pairs: [[0, 1], [1, 3]]}}
