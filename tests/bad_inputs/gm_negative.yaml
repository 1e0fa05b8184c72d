version: 1
neuron_types:
  nrn: {G_m: "-1 uS"}
neurons:
  a: {type: nrn}
