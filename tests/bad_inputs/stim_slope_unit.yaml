version: 1
neurons:
  a: {}
inputs:
  drive: {targets: [a]}
stimuli:
  - {input: drive, kind: ramp, slope: "5 nA/qq"}
