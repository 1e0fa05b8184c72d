version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {count: 3}
  b: {count: 4}
synapses:
  - {from: a, to: b, type: exc, pattern: {file: conn_missing.csv}}
