version: 1
neurons:
  a: {}
inputs:
  drive: {targets: [a]}
stimuli:
  - {input: drvie, kind: constant, value: 1}
