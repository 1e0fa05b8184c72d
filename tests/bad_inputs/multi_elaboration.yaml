version: 1
neurons:
  a: {C: "-5 nF"}
  b: {E_r: "-60 uS"}
  c: {G_m: "1 uSS"}
record: ["nothing*"]
