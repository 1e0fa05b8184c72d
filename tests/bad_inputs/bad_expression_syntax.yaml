version: 1
params:
  base: "-60 mV"
neurons:
  a: {E_r: "base + * 2 mV"}
