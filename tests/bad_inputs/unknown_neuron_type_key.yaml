version: 1
neuron_types:
  nrn: {C: "5 nF", G_mm: "1 uS"}
