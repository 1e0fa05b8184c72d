version: 1
imports: [5]
