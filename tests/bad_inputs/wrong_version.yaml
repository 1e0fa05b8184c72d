version: 2
neurons:
  a: {}
