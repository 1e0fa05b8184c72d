# yaml-language-server: $schema=../../sns.schema.json
# Signal transmission of gain k (docs/equations.md §2.2): U_out = k·U_in, exact at U_in = R.
version: 1
doc: Functional-subnetwork library - signal transmission.
templates:
  transmission:
    doc: >-
      Signal transmission with gain k: g = (k·R·G_m)/(dE − k·R) makes U_out = k·R at U_in = R
      (exact there, within 5 % mid-range for dE = 220 mV). k < 0 needs dE < k·R (inhibition).
    params:
      k: {default: 1, doc: "Gain at U_in = R (non-zero; k > 0 needs dE > k·R).", min: -0.99, max: 5}
      dE: {default: "220 mV", doc: "Synaptic reversal relative to the output neuron's rest."}
      R: {default: "20 mV", doc: "Operating range of both neurons."}
      C: {default: "5 nF", doc: "Membrane capacitance of both neurons."}
      G_m: {default: "1 uS", doc: "Leak conductance of both neurons."}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      transmit: {dE: dE, g_max: "transmission(k=k)"}
    neurons:
      pre: {type: nrn, doc: "Input neuron (U_in)."}
      post: {type: nrn, doc: "Output neuron (U_out = k·U_in)."}
    synapses:
      - {from: pre, to: post, type: transmit}
    ports:
      in: {dir: in, neuron: pre, doc: "Input: drive with current (U = I/G_m) or synapses."}
      out: {dir: out, neuron: post, doc: "Output."}
