version: 1
templates:
  relay:
    neurons:
      n: {}
      m: {}
    ports:
      inp: {dir: in, neuron: n}
      out: {dir: out, neuron: m}
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
instances:
  r: {template: relay}
neurons:
  b: {}
synapses:
  - {from: r.inp, to: b, type: exc}
