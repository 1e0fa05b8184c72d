version: 1
neurons:
  - a
  - b
