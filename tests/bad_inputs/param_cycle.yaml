version: 1
templates:
  t:
    params:
      a: {default: "2 * b"}
      b: {default: "a + 1 mV"}
    neurons:
      x: {E_r: "-60 mV + a"}
instances:
  i: {template: t}
