version: 1
neurons:
  a: {C: "0 nF"}
