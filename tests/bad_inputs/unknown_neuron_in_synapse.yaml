version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  alpha: {}
  beta: {}
synapses:
  - {from: alpah, to: beta, type: exc}
