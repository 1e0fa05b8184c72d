version: 1
neuron_types:
  x: {extends: y}
  y: {extends: x}
neurons:
  a: {type: x}
