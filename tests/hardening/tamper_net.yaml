# A small network with every compiled array non-empty (NaP, synapses, input channels, stimuli,
# instances, record), for the .snsc tamper test (tests/test_hardening_snsc.py).
version: 1
imports: ["../../networks/lib/cpg.yaml"]
synapse_types:
  exc: {g_max: "0.2 uS", dE: "100 mV"}
instances:
  hc: {template: half_center}
neurons:
  m: {}
  grp: {count: 3}
synapses:
  - {from: hc.left, to: m, type: exc}
  - {from: m, to: grp, type: exc}
inputs:
  drive: {targets: [m, grp], scale: "1 nA"}
stimuli:
  - {input: drive, kind: step, value: 5, start: "10 ms"}
record: ["hc.*", "m"]
simulation: {dt: "0.1 ms", duration: "200 ms"}
