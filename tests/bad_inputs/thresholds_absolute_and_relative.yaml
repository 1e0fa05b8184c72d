version: 1
synapse_types:
  exc: {dE: "100 mV", E_lo: "-60 mV", E_hi: "-40 mV", lo: "0 mV", g_max: "0.1 uS"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: exc}
