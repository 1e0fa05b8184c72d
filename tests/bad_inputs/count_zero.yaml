version: 1
neurons:
  a: {count: 0}
