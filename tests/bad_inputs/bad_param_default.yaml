version: 1
params:
  R: "20 0mV"
