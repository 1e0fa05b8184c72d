version: 1
neurons:
  a: {type: nrn
  b: {}
