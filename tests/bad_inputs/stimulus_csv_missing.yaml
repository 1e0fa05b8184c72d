version: 1
neurons:
  a: {}
inputs:
  drive: {targets: [a]}
stimuli:
  - {input: drive, kind: csv, file: nope.csv}
