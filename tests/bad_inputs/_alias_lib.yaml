version: 1
neuron_types:
  nrn: {C: "5 nF", bogus: 1}
