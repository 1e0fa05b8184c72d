version: 1
neuron_types:
  motor: {C: "5 nF"}
neurons:
  a: {type: motr}
