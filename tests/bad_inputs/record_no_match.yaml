version: 1
neurons:
  alpha: {}
record: ["alhpa"]
