neurons:
  a: {}
