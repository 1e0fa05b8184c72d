version: 1
neurons:
  a: {R: "0 mV"}
