version: 1
neurons:
  a: {C: "5 nF", colour: red}
  b: {count: many}
synapses:
  - {from: a, to: b}
