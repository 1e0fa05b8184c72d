version: 1
templates:
  relay:
    neurons:
      n: {}
    ports:
      out: {dir: out, neuron: n}
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
instances:
  r: {template: relay}
neurons:
  b: {}
synapses:
  - {from: r.ot, to: b, type: exc}
