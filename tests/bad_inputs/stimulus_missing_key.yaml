version: 1
neurons:
  a: {}
inputs:
  drive: {targets: [a]}
stimuli:
  - {input: drive, kind: pulse, value: 1, start: "10 ms"}
