# yaml-language-server: $schema=../../sns.schema.json
# Height control of a stance leg (SimRoach2 paper §2.4.4; docs/walking.md): a leg-length estimate
# from three joint angles, compared with a reference, gated by the leg's loaded stance.
version: 1
doc: Functional-subnetwork library - a stance leg's height error (leg length from joint angles, gated by loaded stance).
templates:
  height_control:
    doc: >-
      Leg length as a weighted sum of three joints' perceived positions (an addition network of
      gains k1, k2, k3, Σk ≈ 1 so the sum stays within R), compared with a tonic reference
      U_ref by a subtraction network of gain k_err: err = [k_err·(U_length − U_ref)]⁺ (equal
      levels cancel exactly, so err = 0 at the reference posture however sub-additive the sum
      is). The gains come from the leg's kinematics (the partial derivatives of its height with
      respect to each joint angle); with U rising with each angle where the height falls,
      err grows when the leg is shorter than its reference. The error passes to 'out' through
      a multiplication (gating) chain: a tonic interneuron at R shunts 'out' unless the 'gate'
      neuron is above gate_lo + gate_width (full shunt of the interneuron), so err reaches
      'out' only while the gate is open (the leg's stance-and-load neuron).
    params:
      k1: {default: 0.4, doc: "Addition gain of joint 1.", min: 0.01, max: 5}
      k2: {default: 0.4, doc: "Addition gain of joint 2.", min: 0.01, max: 5}
      k3: {default: 0.2, doc: "Addition gain of joint 3.", min: 0.01, max: 5}
      U_ref: {default: "10 mV", doc: "Level of 'length' at the reference (desired) posture."}
      k_err: {default: 5, doc: "Gain of the subtraction's excitatory path at U_length = R.", min: 0.01, max: 5}
      gate_lo: {default: "14 mV", doc: "Gate level (above rest) where the gate starts to open."}
      gate_width: {default: "1 mV", doc: "The gate is fully open gate_width above gate_lo."}
      dE_exc: {default: "220 mV"}
      dE_inh: {default: "-40 mV"}
      dE_shunt: {default: "-1 mV"}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
      relay: {C: "1 nF", G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      add1: {dE: dE_exc, g_max: "addition(k=k1)"}
      add2: {dE: dE_exc, g_max: "addition(k=k2)"}
      add3: {dE: dE_exc, g_max: "addition(k=k3)"}
      exc: {dE: dE_exc, g_max: "transmission(k=k_err)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=k_err, R=R, dE=dE_exc, G_m=G_m), dE_exc=dE_exc)"}
      transmit: {dE: dE_exc, g_max: "transmission(k=1)"}
      shunt_gate: {dE: dE_shunt, g_max: "shunt(R=R)", E_lo: "-60 mV + gate_lo", E_hi: "-60 mV + gate_lo + gate_width"}
      shunt: {dE: dE_shunt, g_max: "shunt()"}
    neurons:
      j1: {type: relay, doc: "Joint 1's perceived position (relay)."}
      j2: {type: relay, doc: "Joint 2's perceived position (relay)."}
      j3: {type: relay, doc: "Joint 3's perceived position (relay)."}
      length: {type: nrn, doc: "k1·U_j1 + k2·U_j2 + k3·U_j3 (sub-additive): rises as the leg shortens."}
      ref: {type: nrn, I_bias: "U_ref * G_m", doc: "Tonic reference: 'length' at the desired posture."}
      err: {type: nrn, doc: "[k_err·(U_length − U_ref)]⁺: the leg is shorter than desired."}
      gate: {type: relay, doc: "Gate (the leg's stance-and-load neuron, copied)."}
      inter: {type: nrn, I_bias: "R * G_m", doc: "Tonic at R: shunts 'out' while the gate is closed."}
      out: {type: nrn, doc: "err while the gate is open, ≈ 0 otherwise."}
    synapses:
      - {from: j1, to: length, type: add1}
      - {from: j2, to: length, type: add2}
      - {from: j3, to: length, type: add3}
      - {from: length, to: err, type: exc}
      - {from: ref, to: err, type: inh}
      - {from: err, to: out, type: transmit}
      - {from: gate, to: inter, type: shunt_gate}
      - {from: inter, to: out, type: shunt}
    ports:
      j1: {dir: in, neuron: j1}
      j2: {dir: in, neuron: j2}
      j3: {dir: in, neuron: j3}
      gate: {dir: in, neuron: gate, doc: "Opens above gate_lo + gate_width (the leg's stance AND load)."}
      length: {dir: out, neuron: length}
      err: {dir: out, neuron: err}
      out: {dir: out, neuron: out, doc: "Height error while the gate is open."}
