version: 1
synapse_types:
  transmit: {dE: "100 mV", g_max: "transmission(kk=1)"}
neurons:
  a: {}
  b: {}
synapses:
  - {from: a, to: b, type: transmit}
