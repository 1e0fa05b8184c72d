version: 1
templates:
  t:
    neurons:
      n: {}
    instances:
      again: {template: t}
instances:
  i: {template: t}
