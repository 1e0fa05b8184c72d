version: 1
templates:
  relay:
    params:
      k: {dim: dimensionless}
    neurons:
      n: {}
instances:
  r: {template: relay}
