version: 1
synapse_types:
  exc: {dE: "100 mV", g_max: "0.1 uS"}
neurons:
  a: {count: 2}
  b: {count: 2}
synapses:
  - {from: a, to: b, type: exc, pattern: {pairs: [[0, 1], [4611686018427387904, 0]]}}
  - {from: a, to: b, type: exc, pattern: {pairs: [[1, 0], [0, 4611686018427387904]]}}
  - {from: a, to: b, type: exc, pattern: {pairs: [[-4611686018427387904, 0]]}}
  - {from: a, to: b, type: exc, pattern: {pairs: [[0, -4611686018427387904]]}}
  - {from: a, to: b, type: exc, pattern: {pairs: [[9223372036854775808, 1]]}}
