version: 1
synapse_types:
  transmit: {dE: "100 mV", g_max: "transmission(k=9)"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: transmit}
