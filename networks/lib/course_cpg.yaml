# yaml-language-server: $schema=../../sns.schema.json
# The 2018 CWRU course CPG (AnimatLab file SimpleCPG_Standalone.asim), rebuilt in YAML from the
# parameters listed in docs/equations.md §1.5(d). AnimatLab units translated: µS, mV, nF, ms.
version: 1
doc: AnimatLab cross-check - the EMAE 477 course CPG with half-centres, interneurons and a speed neuron.
templates:
  course_cpg:
    doc: >-
      Each half-centre (GMaxCa = 1 µS NaP; S = ±0.04581 /mV, E_m = −40 mV, E_h = −60 mV absolute,
      τ_h,max = 581 ms, E_Na = +50 mV) excites its own interneuron (E = +300 mV, 0.118 µS,
      −60…−20 mV), which inhibits the opposite half-centre (E = −100 mV, 1.061 µS, −60…−20 mV).
      A 'speed' neuron excites both (E = +160 mV, 0.05 µS, −60…−40 mV). Locked without drive;
      oscillates from ≈ 4 nA of speed current, faster with more. m is instantaneous here (AnimatLab
      integrates it with τ_m ≤ 2 ms).
    params:
      tau_h_max: {default: "581 ms"}
      G_Na: {default: "1 uS"}
    neuron_types:
      hc:
        C: "5 nF"
        G_m: "1 uS"
        E_r: "-60 mV"
        R: "20 mV"
        nap:
          G_Na: G_Na
          E_Na: "50 mV"
          S_m: "0.04581 /mV"
          E_m: "-40 mV"
          S_h: "-0.04581 /mV"
          E_h: "-60 mV"
          tau_h_max: tau_h_max
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
    synapse_types:
      hc_to_in: {E_syn: "300 mV", g_max: "0.118 uS", E_lo: "-60 mV", E_hi: "-20 mV"}
      in_to_hc: {E_syn: "-100 mV", g_max: "1.061 uS", E_lo: "-60 mV", E_hi: "-20 mV"}
      speed_to_hc: {E_syn: "160 mV", g_max: "0.05 uS", E_lo: "-60 mV", E_hi: "-40 mV"}
    neurons:
      hc1: {type: hc, V0: "-40 mV"}
      hc2: {type: hc}
      in1: {type: nrn}
      in2: {type: nrn}
      speed: {type: nrn}
    synapses:
      - {from: hc1, to: in1, type: hc_to_in}
      - {from: hc2, to: in2, type: hc_to_in}
      - {from: in1, to: hc2, type: in_to_hc}
      - {from: in2, to: hc1, type: in_to_hc}
      - {from: speed, to: hc1, type: speed_to_hc}
      - {from: speed, to: hc2, type: speed_to_hc}
    ports:
      speed: {dir: in, neuron: speed, doc: "Speed command: tonic current 0–20 nA."}
      hc1: {dir: inout, neuron: hc1}
      hc2: {dir: inout, neuron: hc2}
