version: 1
neurons:
  a: {C: "5 mV"}
