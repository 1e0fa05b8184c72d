version: 1
templates:
  inner:
    neurons: {x: {}}
    ports: {out: {dir: out, neuron: x}}
  outer:
    instances: {i: {template: inner}}
instances:
  o: {template: outer}
neurons:
  y: {}
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
synapses:
  - {from: o.j.out, to: y, type: exc}
