version: 1
neuron_types:
  nrn: {C: "10 nF"}
