# yaml-language-server: $schema=../../sns.schema.json
# The PI joint controller of SimRoach2 (paper §2.4.2, Figure 4; docs/equations.md §3).
version: 1
doc: Functional-subnetwork library - PI joint position controller.
imports: [integrator.yaml]
templates:
  pi_controller:
    doc: >-
      CP and PP carry the angle map I = A·θ + B (B as tonic current, A·θ injected); two
      subtraction neurons give the errors [CP − PP]⁺ and [PP − CP]⁺ (only one can be active);
      each excites its motor neuron (G_syn,P, proportional path) and one side of an integrator
      (g_int, 10 nS in the paper). The integral positive/negative neurons are [U1 − Zero]⁺ and
      [U2 − Zero]⁺, where the tonic Zero neuron sits at the integrator's D = 0 point U_mid, so
      they subtract out the integrator's steady activation and only one is active (D > 0 or D < 0);
      each excites its motor neuron (G_syn,I). 'reset' zeroes the integral.
    params:
      theta_min: {default: 0.5, doc: "Joint angle (rad) mapped to U = 0 (A = G_m·R/(θmax − θmin), B = −A·θmin)."}
      theta_max: {default: 2.5, doc: "Joint angle (rad) mapped to U = R."}
      k_P: {default: 1, doc: "Proportional gain error → MN (G_syn,P = transmission(k=k_P)).", min: 0.01, max: 10}
      k_I: {default: 2, doc: "Integral output gain → MN (G_syn,I = transmission(k=k_I)).", min: 0.01, max: 10}
      g_int: {default: "0.01 uS", doc: "Error → integrator synapse (speed of integration; 10 nS in the paper). 0 disables the integral path."}
      dE_int: {default: "194 mV", doc: "Reversal of the error → integrator synapse."}
      C_int: {default: "5 nF", doc: "Integrator capacitance."}
      dE_exc: {default: "220 mV"}
      dE_inh: {default: "-40 mV"}
      dE_int_inh: {default: "-40 mV", doc: "Integrator mutual inhibition reversal."}
      R: {default: "20 mV"}
      C: {default: "5 nF"}
      G_m: {default: "1 uS"}
    neuron_types:
      nrn: {C: C, G_m: G_m, E_r: "-60 mV", R: R}
      position: {extends: nrn, I_bias: "angle_to_current_B(theta_min=theta_min, theta_max=theta_max, R=R, G_m=G_m)"}
    synapse_types:
      exc: {dE: dE_exc, g_max: "transmission(k=1)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=1, R=R, dE=dE_exc, G_m=G_m), dE_exc=dE_exc)"}
      to_int: {dE: dE_int, g_max: g_int}
      gain_P: {dE: dE_exc, g_max: "transmission(k=k_P)"}
      gain_I: {dE: dE_exc, g_max: "transmission(k=k_I)"}
    neurons:
      cp: {type: position, doc: "Commanded position: U = A·θ_cmd + B over G_m."}
      pp: {type: position, doc: "Perceived position: U = A·θ + B over G_m."}
      err_pos: {type: nrn, doc: "[CP − PP]⁺: joint must move up."}
      err_neg: {type: nrn, doc: "[PP − CP]⁺: joint must move down."}
      zero:
        type: nrn
        I_bias: "(integrator_mid(R=R, dE=dE_int_inh))*G_m"
        V0: "-60 mV + integrator_mid(R=R, dE=dE_int_inh)"
        doc: "Zero: tonic, at U_mid, the integrator's D = 0 level."
      int_pos: {type: nrn, doc: "Integral positive [U1 − Zero]⁺."}
      int_neg: {type: nrn, doc: "Integral negative [U2 − Zero]⁺."}
      mn_pos: {type: nrn, doc: "Motor neuron of the muscle that raises θ."}
      mn_neg: {type: nrn, doc: "Motor neuron of the muscle that lowers θ."}
    instances:
      int: {template: integrator, params: {C: C_int, dE: dE_int_inh, R: R, G_m: G_m}}
    synapses:
      - {from: cp, to: err_pos, type: exc}
      - {from: pp, to: err_pos, type: inh}
      - {from: pp, to: err_neg, type: exc}
      - {from: cp, to: err_neg, type: inh}
      - {from: err_pos, to: mn_pos, type: gain_P}
      - {from: err_neg, to: mn_neg, type: gain_P}
      - {from: err_pos, to: int.inc, type: to_int}
      - {from: err_neg, to: int.dec, type: to_int}
      - {from: int.pos, to: int_pos, type: exc}
      - {from: zero, to: int_pos, type: inh}
      - {from: int.neg, to: int_neg, type: exc}
      - {from: zero, to: int_neg, type: inh}
      - {from: int_pos, to: mn_pos, type: gain_I}
      - {from: int_neg, to: mn_neg, type: gain_I}
    ports:
      cp: {dir: inout, neuron: cp, doc: "Commanded position: inject A·θ_cmd (nA), or drive it by synapses (a stepping network)."}
      pp: {dir: inout, neuron: pp, doc: "Perceived position: inject A·θ (nA); also a source for position detectors."}
      reset: {dir: in, neuron: int.reset, doc: "Drive to R to zero the integral."}
      err_pos: {dir: out, neuron: err_pos}
      err_neg: {dir: out, neuron: err_neg}
      int_pos: {dir: out, neuron: int_pos}
      int_neg: {dir: out, neuron: int_neg}
      mn_pos: {dir: inout, neuron: mn_pos, doc: "Motor neuron raising θ (inout: a stepping network may gate it)."}
      mn_neg: {dir: inout, neuron: mn_neg, doc: "Motor neuron lowering θ (inout: a stepping network may gate it)."}
