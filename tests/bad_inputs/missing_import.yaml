version: 1
imports:
  - no_such_file.yaml
