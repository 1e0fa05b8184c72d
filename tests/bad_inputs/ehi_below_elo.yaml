version: 1
synapse_types:
  exc: {E_syn: "0 mV", E_lo: "-40 mV", E_hi: "-60 mV", g_max: "0.1 uS"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: exc}
