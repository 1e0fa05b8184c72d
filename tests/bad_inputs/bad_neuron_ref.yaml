version: 1
neurons:
  a: {count: 2}
inputs:
  drive: {targets: ["a[3]"]}
