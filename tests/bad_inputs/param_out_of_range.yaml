version: 1
templates:
  relay:
    params:
      k: {default: 0.5, min: 0.1, max: 0.9}
    neurons:
      n: {}
instances:
  r: {template: relay, params: {k: 1.5}}
