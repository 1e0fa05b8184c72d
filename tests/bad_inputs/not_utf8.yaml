version: 1
doc: "ÿ"
