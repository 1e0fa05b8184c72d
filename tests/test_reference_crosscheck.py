"""Cross-check the numba kernel against a plain numpy implementation on a random network."""

from __future__ import annotations

import numpy as np

import sns_compiler as sns

NET = """
version: 1
neuron_types:
  plain: {C: "4 nF", G_m: "0.8 uS", E_r: "-60 mV", R: "20 mV"}
  slow: {C: "20 nF", G_m: "1.3 uS", E_r: "-55 mV", R: "25 mV", I_bias: "3 nA"}
  bursty:
    C: "5 nF"
    nap: {G_Na: "nap_rest_at_R()", dE_Na: "110 mV", tau_h_max: "250 ms"}
synapse_types:
  exc: {dE: "150 mV", g_max: "0.05 uS"}
  inh: {dE: "-40 mV", g_max: "0.2 uS"}
  shunt: {dE: "0 mV", g_max: "0.5 uS", lo: "5 mV", R: "10 mV"}
neurons:
  a: {type: plain, count: 120}
  b: {type: slow, count: 60}
  c: {type: bursty, count: 20}
synapses:
  - {from: a, to: a, type: exc, pattern: {random: {fan_in: 8, seed: 1}}}
  - {from: a, to: b, type: exc, pattern: {random: {p: 0.1, seed: 2}}}
  - {from: b, to: a, type: inh, pattern: {random: {fan_in: 4, seed: 3}}}
  - {from: b, to: c, type: shunt, pattern: {random: {fan_in: 3, seed: 4}}}
  - {from: c, to: a, type: inh, pattern: {random: {fan_in: 2, seed: 5}}}
  - {from: c, to: c, type: inh, pattern: {random: {fan_in: 1, seed: 6}}}
inputs:
  drive: {targets: [a, "c[0:5]"], scale: "1 nA"}
"""


def reference(g: sns.NetworkGraph, steps: int, dt: float, drive_idx: np.ndarray, drive: float):
    """Plain numpy exponential Euler of the same equations (no CSR, no classes)."""
    nb, nap = g.neurons, g.nap
    V = nb["V0"].copy()
    has = g.has_nap
    zh = nap["K_h"][has] * np.exp(nap["S_h"][has] * (nap["E_h"][has] - V[has]))
    h = 1 / (1 + zh)
    I_ext = np.zeros(g.n_neurons)
    I_ext[drive_idx] = drive
    for _ in range(steps):
        a = np.clip((V[g.pre] - g.syn["E_lo"]) / (g.syn["E_hi"] - g.syn["E_lo"]), 0, 1)
        G = np.zeros(g.n_neurons)
        I = np.zeros(g.n_neurons)
        np.add.at(G, g.post, g.syn["g_max"] * a)
        np.add.at(I, g.post, g.syn["g_max"] * a * g.syn["E_syn"])
        m = 1 / (1 + nap["K_m"][has] * np.exp(nap["S_m"][has] * (nap["E_m"][has] - V[has])))
        gna = np.zeros(g.n_neurons)
        gna[has] = nap["G_Na"][has] * m * h
        Gt = nb["G_m"] + G + gna
        It = nb["G_m"] * nb["E_r"] + I + gna * np.nan_to_num(nap["E_Na"]) + nb["I_bias"] + I_ext
        Vinf = It / Gt
        z = nap["K_h"][has] * np.exp(nap["S_h"][has] * (nap["E_h"][has] - V[has]))
        hinf = 1 / (1 + z)
        tau = nap["tau_h_max"][has] * hinf * np.sqrt(z)
        h = hinf + (h - hinf) * np.exp(-dt / tau)
        V = Vinf + (V - Vinf) * np.exp(-Gt * dt / nb["C"])
    return V, h


def test_numba_kernel_matches_numpy_reference(write):
    g = sns.load_graph(write(NET))
    assert g.n_neurons == 200
    assert g.n_synapses > 1000
    net = sns.compile_graph(g)
    sim = sns.Simulator(net, dt=0.2)
    steps = 3000
    rec = sim.run(steps * 0.2, stimuli=[{"input": "drive", "kind": "constant", "value": 6.0}])
    V_ref, h_ref = reference(g, steps, 0.2, g.inputs["drive"].targets, 6.0)
    assert np.max(np.abs(rec.V[-1] - V_ref)) < 1e-9
    assert np.max(np.abs(sim.h - h_ref)) < 1e-12
    # the network is not trivially at rest
    assert np.ptp(rec.V[-1]) > 5.0
