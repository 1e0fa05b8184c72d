version: 1
templates:
  t:
    params:
      k: {default: 0.5, min: "1 mV"}
    neurons:
      x: {I_bias: "k * 1 nA"}
instances:
  i: {template: t}
