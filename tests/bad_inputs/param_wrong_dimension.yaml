version: 1
templates:
  relay:
    params:
      E: {default: "-60 mV"}
    neurons:
      n: {E_r: E}
instances:
  r: {template: relay, params: {E: "5 nA"}}
