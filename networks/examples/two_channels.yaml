# yaml-language-server: $schema=../../sns.schema.json
# One template used twice: a gain stage (transmission of gain k) feeding an addition neuron.
# Channel a has k = 1, channel b has k = 0.5; the sum neuron adds both (docs/equations.md §2.4).
version: 1
doc: A transmission template instantiated twice with different gains, summed by an addition neuron.
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
templates:
  gain:
    doc: Signal transmission with gain k (g from the transmission rule).
    params:
      k: {default: 1, doc: "Gain at U_pre = R.", min: 0.05, max: 0.9999}
      dE: {default: "220 mV"}
    synapse_types:
      transmit: {dE: dE, g_max: "transmission(k=k)"}
    neurons:
      input: {type: nrn}
      output: {type: nrn}
    synapses:
      - {from: input, to: output, type: transmit}
    ports:
      in: {dir: in, neuron: input}
      out: {dir: out, neuron: output}
synapse_types:
  add: {dE: "220 mV", g_max: "addition(k=1)"}
instances:
  a: {template: gain, params: {k: 0.999}}
  b: {template: gain, params: {k: 0.5}}
neurons:
  sum: {type: nrn}
synapses:
  - {from: a.out, to: sum, type: add}
  - {from: b.out, to: sum, type: add}
inputs:
  in_a: {targets: [a.in], scale: "1 nA"}
  in_b: {targets: [b.in], scale: "1 nA"}
stimuli:
  - {input: in_a, kind: step, value: 10, start: "20 ms"}
  - {input: in_b, kind: pulse, value: 20, start: "100 ms", width: "100 ms"}
record: ["a.*", "b.*", "sum"]
simulation: {dt: "0.1 ms", duration: "300 ms"}
