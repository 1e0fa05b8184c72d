version: 1
params:
  base: "-60 mV"
neurons:
  a: {E_r: "bsae + 2 mV"}
