version: 1
templates:
  relay:
    params:
      gain: {default: 1}
    neurons:
      n: {}
instances:
  r: {template: relay, params: {gian: 2}}
