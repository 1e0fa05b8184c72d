# yaml-language-server: $schema=../../sns.schema.json
# Fast-minus-slow differentiator (docs/equations.md §2.9).
version: 1
doc: Functional-subnetwork library - differentiator.
templates:
  differentiator:
    doc: >-
      The input drives a fast (τ_f) and a slow (τ_s) neuron through identical k = 1 transmission
      synapses; a subtraction network outputs [fast − slow]⁺ ≈ k·(τ_s − τ_f)·dU_in/dt for inputs
      slower than 1/τ_s. A full-scale step gives the pulse k·R·(e^(−t/τ_s) − e^(−t/τ_f)), peaking
      at t* = τ_f·τ_s·ln(τ_s/τ_f)/(τ_s − τ_f). The capacitances are C = τ·(G_m + g), so the time
      constants are exact while the input is at R (at small inputs they are up to (1 + g/G_m) longer).
      Choose τ_s = τ_f + R/max_slope (rule differentiator_tau_slow) to map the largest slope to R.
    params:
      tau_fast: {default: "5 ms", doc: "Fast time constant."}
      tau_slow: {default: "205 ms", doc: "Slow time constant (> tau_fast); e.g. differentiator_tau_slow(...)."}
      k: {default: 0.5, doc: "Gain of the output subtraction (k ≤ 0.5 keeps t* within 5 %).", min: 0.01, max: 1}
      dE_exc: {default: "220 mV"}
      dE_inh: {default: "-40 mV"}
      R: {default: "20 mV"}
      G_m: {default: "1 uS"}
      C_in: {default: "0.1 nF", doc: "Input neuron capacitance (fast relay)."}
      C_out: {default: "0.5 nF", doc: "Output neuron capacitance."}
    neuron_types:
      nrn: {C: "5 nF", G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      copy: {dE: dE_exc, g_max: "transmission(k=1)"}
      exc: {dE: dE_exc, g_max: "transmission(k=k)"}
      inh: {dE: dE_inh, g_max: "subtraction(g_exc=transmission(k=k, R=R, dE=dE_exc, G_m=G_m), dE_exc=dE_exc)"}
    neurons:
      input: {type: nrn, C: C_in}
      fast: {type: nrn, C: "tau_fast*(G_m + transmission(k=1, R=R, dE=dE_exc, G_m=G_m))"}
      slow: {type: nrn, C: "tau_slow*(G_m + transmission(k=1, R=R, dE=dE_exc, G_m=G_m))"}
      out: {type: nrn, C: C_out}
    synapses:
      - {from: input, to: fast, type: copy}
      - {from: input, to: slow, type: copy}
      - {from: fast, to: out, type: exc}
      - {from: slow, to: out, type: inh}
    ports:
      in: {dir: in, neuron: input, doc: "Signal to differentiate."}
      out: {dir: out, neuron: out, doc: "[k·(fast − slow)]⁺: rising inputs only."}
