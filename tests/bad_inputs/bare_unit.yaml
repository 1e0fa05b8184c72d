version: 1
neurons:
  a: {E_r: "mV"}
