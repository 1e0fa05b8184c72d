version: 1
neuron_types:
  base: &b {C: "5 nF"}
neurons:
  a:
    <<: *b
