version: 1
imports:
  - cycle_b.yaml
