version: 1
imports:
  - cycle_a.yaml
