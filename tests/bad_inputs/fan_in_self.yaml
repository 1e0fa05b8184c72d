version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {count: 3}
synapses:
  - {from: a, to: a, type: exc, pattern: {random: {fan_in: 3, seed: 1}}}
