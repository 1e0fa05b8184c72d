version: 1
templates:
  relay:
    neurons:
      n: {}
instances:
  r: {template: rely}
