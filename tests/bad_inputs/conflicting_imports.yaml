version: 1
imports:
  - _lib_one.yaml
  - _lib_two.yaml
neurons:
  a: {type: nrn}
