version: 1
neurons:
  a: {}
  a: {}
