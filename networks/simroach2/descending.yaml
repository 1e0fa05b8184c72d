# yaml-language-server: $schema=../../sns.schema.json
# Descending commands of SimRoach2 (paper §2.4.1: "stand or walk, and in which direction"):
# walk/stand and a speed command (stride length). Forward walking only, as in the paper.
version: 1
doc: SimRoach2 descending commands.
templates:
  descending:
    doc: >-
      'walk' (an input: U = R to walk) silences the tonic 'stand' neuron, [R − walk]⁺ (a bias of
      R·G_m and an inhibitory synapse of G_m·R/40 µS at dE = −40 mV that cancels it exactly at
      walk = R): stand vetoes every leg's swing start and shunts every joint's stroke to 2 %,
      so the legs hold their rest posture. 'slow' (an input: U = R for a short stride) shunts
      every joint's stroke to the legs' c_stride: the speed command.
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
      tonic: {extends: nrn, I_bias: "20 nA"}
    synapse_types:
      cancel: {dE: "-40 mV", g_max: "0.5 uS"}
    neurons:
      walk: {type: nrn, doc: "Walk command (input)."}
      slow: {type: nrn, doc: "Short-stride command (input)."}
      stand: {type: tonic, V0: "-40 mV", doc: "[R − walk]⁺."}
    synapses:
      - {from: walk, to: stand, type: cancel}
    ports:
      walk: {dir: in, neuron: walk}
      slow: {dir: inout, neuron: slow}
      stand: {dir: out, neuron: stand}
