# yaml-language-server: $schema=../../sns.schema.json
# Cruse's inter-leg influences 1-3 (SimRoach2 paper Table 2 and Figure 6; docs/equations.md §4).
# Each acts on the receiving leg's swing-trigger neuron, which also carries that leg's own PEP
# signal ('pep'): swing starts when the trigger reaches its threshold, so an influence that raises
# (lowers) the trigger moves the PEP anteriorly (posteriorly).
version: 1
doc: Functional-subnetwork library - Cruse inter-leg influences 1 (inhibition), 2 (differentiator), 3 (integrator).
imports: [differentiator.yaml, integrator.yaml]
templates:
  cruse_influence_1:
    doc: >-
      Influence 1 (rostral): while the posterior leg swings, the anterior leg's swing start is
      inhibited. trigger = [pep − swing]⁺, a subtraction network: posterior swing at R cancels a
      full-scale PEP signal exactly (g_inh = −g_exc·dE_exc/dE_inh).
    params:
      k: {default: 1, doc: "Gain of the PEP signal onto the trigger.", min: 0.01, max: 5}
      dE_exc: {default: "220 mV"}
      dE_inh: {default: "-40 mV"}
      R: {default: "20 mV"}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      exc: {dE: dE_exc, g_max: "transmission(k=k)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=k, R=R, dE=dE_exc), dE_exc=dE_exc)"}
    neurons:
      pep: {type: nrn, doc: "Receiving (anterior) leg's PEP signal."}
      swing: {type: nrn, doc: "Relay of the posterior leg's swing neuron."}
      trigger: {type: nrn, doc: "Anterior leg's swing trigger."}
    synapses:
      - {from: pep, to: trigger, type: exc}
      - {from: swing, to: trigger, type: inh}
    ports:
      pep: {dir: in, neuron: pep}
      swing: {dir: in, neuron: swing, doc: "Posterior leg in swing (U = R)."}
      trigger: {dir: out, neuron: trigger}

  cruse_influence_2:
    doc: >-
      Influence 2 (rostral and contralateral): when the posterior leg enters stance, the anterior
      leg's swing start is excited momentarily. A differentiator on the posterior stance signal
      gives the pulse k_d·R·(e^(−t/τ_s) − e^(−t/τ_f)) peaking at t* = τ_f·τ_s·ln(τ_s/τ_f)/(τ_s − τ_f);
      it adds onto the trigger with gain k_inf. τ_s sets how long the influence lasts.
    params:
      tau_fast: {default: "5 ms"}
      tau_slow: {default: "100 ms", doc: "Duration of the influence."}
      k_diff: {default: 0.5, doc: "Differentiator gain (≤ 0.5 keeps t* within 5 %)."}
      k_inf: {default: 1, doc: "Gain of the influence onto the trigger.", min: 0.01, max: 5}
      k_pep: {default: 1, doc: "Gain of the PEP signal onto the trigger.", min: 0.01, max: 5}
      dE_exc: {default: "220 mV"}
      R: {default: "20 mV"}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      add_pep: {dE: dE_exc, g_max: "addition(k=k_pep)"}
      add_inf: {dE: dE_exc, g_max: "addition(k=k_inf)"}
    instances:
      diff: {template: differentiator, params: {tau_fast: tau_fast, tau_slow: tau_slow, k: k_diff, R: R}}
    neurons:
      pep: {type: nrn}
      trigger: {type: nrn}
    synapses:
      - {from: pep, to: trigger, type: add_pep}
      - {from: diff.out, to: trigger, type: add_inf}
    ports:
      pep: {dir: in, neuron: pep}
      stance: {dir: in, neuron: diff.in, doc: "Posterior leg's stance signal (steps to R at touch-down)."}
      trigger: {dir: out, neuron: trigger}

  cruse_influence_3:
    doc: >-
      Influence 3 (caudal and contralateral): while the anterior leg is in stance, the posterior
      leg's swing start is excited more and more. The anterior stance signal drives one side of an
      integrator through g_in, so D ramps at g_in·(dE_in − U1)/C_int; the integral positive
      neuron [U1 − Zero]⁺ adds onto the trigger with gain k_inf. The anterior leg's swing signal
      resets the integrator (D = 0, no influence).
    params:
      g_in: {default: "0.01 uS", doc: "Stance → integrator synapse."}
      dE_in: {default: "194 mV"}
      C_int: {default: "50 nF", doc: "Integrator capacitance (rate ∝ 1/C_int)."}
      dE_int: {default: "-40 mV", doc: "Integrator mutual-inhibition reversal."}
      k_inf: {default: 2, doc: "Gain of the integral onto the trigger.", min: 0.01, max: 5}
      k_pep: {default: 1, doc: "Gain of the PEP signal onto the trigger.", min: 0.01, max: 5}
      dE_exc: {default: "220 mV"}
      dE_inh: {default: "-40 mV"}
      R: {default: "20 mV"}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      to_int: {dE: dE_in, g_max: g_in}
      exc: {dE: dE_exc, g_max: "transmission(k=1)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=1, R=R, dE=dE_exc), dE_exc=dE_exc)"}
      add_pep: {dE: dE_exc, g_max: "addition(k=k_pep)"}
      add_inf: {dE: dE_exc, g_max: "addition(k=k_inf)"}
    instances:
      int: {template: integrator, params: {C: C_int, dE: dE_int, R: R}}
    neurons:
      stance: {type: nrn, doc: "Relay of the anterior leg's stance neuron."}
      zero:
        type: nrn
        I_bias: "(integrator_mid(R=R, dE=dE_int))*1 uS"
        V0: "-60 mV + integrator_mid(R=R, dE=dE_int)"
        doc: "Zero: the integrator's D = 0 level."
      integral: {type: nrn, doc: "[U1 − Zero]⁺: grows with time spent in stance."}
      pep: {type: nrn}
      trigger: {type: nrn}
    synapses:
      - {from: stance, to: int.inc, type: to_int}
      - {from: int.pos, to: integral, type: exc}
      - {from: zero, to: integral, type: inh}
      - {from: pep, to: trigger, type: add_pep}
      - {from: integral, to: trigger, type: add_inf}
    ports:
      pep: {dir: in, neuron: pep}
      stance: {dir: in, neuron: stance, doc: "Anterior leg in stance (U = R)."}
      swing: {dir: in, neuron: int.reset, doc: "Anterior leg in swing (U = R) resets the influence."}
      trigger: {dir: out, neuron: trigger}
