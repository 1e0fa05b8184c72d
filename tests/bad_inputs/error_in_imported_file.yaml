version: 1
imports:
  lib: _alias_lib.yaml
neurons:
  a: {type: lib.nrn}
