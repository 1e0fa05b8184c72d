version: 1
neuron:
  a: {}
