version: 1
synapse_types:
  exc: {dE: "220 mV", g_max: "transmission(1)"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: exc}
