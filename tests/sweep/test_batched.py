"""The batched kernel: K variants in one call equal K separate Simulator runs (to 1e-12 mV; in
fact bit for bit), including stimuli per variant, long CSR rows, NaP (with an m-gate where the
kernel has one) and a variant that diverges."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import compile_file
from sns_compiler.errors import SNSError
from sns_compiler.kernel_batched import TAUM_ROW, TAUMMAX_ROW, BatchedSimulator, structure_difference
from sns_compiler.simulator import Simulator

ROOT = Path(__file__).resolve().parents[2]
HC = ROOT / "networks" / "examples" / "half_center.yaml"
TOL = 1e-12  # mV


def _separate(nets, duration, stimuli, record=None, dt=None):
    return [
        Simulator(n, dt).run(duration, record=record, stimuli=s) for n, s in zip(nets, stimuli, strict=True)
    ]


def _assert_equal(batched, separate):
    for b, s in zip(batched, separate, strict=True):
        assert b.names == s.names
        np.testing.assert_array_equal(b.t, s.t)
        assert b.V.shape == s.V.shape
        assert np.max(np.abs(b.V - s.V)) <= TOL
        assert b.complete == s.complete and b.nonfinite == s.nonfinite
        assert b.meta.keys() == s.meta.keys()
        for key in s.meta:
            np.testing.assert_array_equal(b.meta[key], s.meta[key])


def test_half_centre_variants_with_their_own_stimuli():
    deltas = [0.01, 0.05, 0.1, 0.3, 1.0, -0.2]
    nets = [compile_file(HC, {"delta": f"{d} mV"}) for d in deltas]
    stims = [[{"input": "kick", "kind": "step", "value": 0.3 * k, "start": 200.0}] for k in range(len(nets))]
    batched = BatchedSimulator(nets).run(3000.0, stimuli=stims)
    separate = _separate(nets, 3000.0, stims)
    _assert_equal(batched, separate)
    # the variants really differ (the test is not comparing one trajectory with itself)
    assert np.max(np.abs(batched[0].V - batched[4].V)) > 1.0
    # bit-identical, in fact
    assert all(np.array_equal(b.V, s.V) for b, s in zip(batched, separate, strict=True))


def _dense_network(tmp: Path, n: int = 37, k: int = 7, seed: int = 1) -> Path:
    """A network of n neurons, each with k random presynaptic partners (rows of 7: the 4-wide sums
    and the remainder), from a pattern file, and a few NaP neurons."""
    rng = np.random.default_rng(seed)
    pairs = []
    for i in range(n):
        pre = rng.choice([j for j in range(n) if j != i], size=k if i % 5 else 1, replace=False)
        pairs += [(int(p), i) for p in pre]
    np.save(tmp / "pairs.npy", np.array(pairs, dtype=np.int32))
    (tmp / "dense.yaml").write_text(
        """version: 1
params:
  g: "0.05 uS"
  bias: "3 nA"
neuron_types:
  nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", I_bias: bias}
  pace:
    C: "5 nF"
    G_m: "1 uS"
    E_r: "-60 mV"
    nap: {G_Na: "1.5 uS", dE_Na: "110 mV", S_m: "0.05 /mV", dE_m: "20 mV", S_h: "-0.05 /mV",
          dE_h: "0 mV", tau_h_max: "300 ms"}
synapse_types:
  exc: {dE: "60 mV", g_max: g}
neurons:
  pop: {type: nrn, count: 37}
  p0: {type: pace, V0: "-40 mV"}
  p1: {type: pace}
  p2: {type: pace, V0: "-50 mV"}
synapses:
  - {from: pop, to: pop, type: exc, pattern: {file: pairs.npy}}
  - {from: p0, to: "pop[0]", type: exc}
  - {from: "pop[3]", to: p1, type: exc}
inputs:
  drive: {targets: ["pop[1]", "pop[2]", p2], scale: "1 nA"}
"""
    )
    return tmp / "dense.yaml"


def test_long_rows_weights_thresholds_and_nap_values_differ(tmp_path):
    path = _dense_network(tmp_path)
    base = [
        compile_file(path, {"g": f"{g} uS", "bias": f"{b} nA"})
        for g, b in ((0.02, 1.0), (0.08, 4.0), (0.3, 2.0))
    ]
    assert max(np.diff(base[0].indptr)) >= 7
    rng = np.random.default_rng(5)
    nets = []
    for j in range(8):
        net = base[j % 3]
        cls_par = net.cls_par.copy()
        cls_par[0] += rng.uniform(-3, 3, cls_par.shape[1])  # other thresholds, same classes
        nap_par = net.nap_par.copy()
        nap_par[0] *= 1 + 0.1 * j
        if TAUM_ROW >= 0 and nap_par.shape[0] > TAUM_ROW and j % 3 == 1:
            nap_par[TAUM_ROW] = 2.0 + j  # the m-gate as a state of its own, constant τ_m
        if TAUMMAX_ROW >= 0 and nap_par.shape[0] > TAUMMAX_ROW and j % 3 == 2:
            nap_par[TAUMMAX_ROW] = 3.0 + j  # voltage-dependent τ_m(V) = τ_m,max·m∞·√z_m
        V0 = net.V0 + rng.uniform(0, 10, net.n_neurons)
        nets.append(
            dataclasses.replace(
                net, cls_par=cls_par, nap_par=nap_par, V0=V0, syn_w=net.syn_w * (1 + 0.05 * j)
            )
        )
    stims = [
        [{"input": "drive", "kind": "sine", "amplitude": 1.0 + j, "frequency": 0.004 * (j + 1)}]
        for j in range(8)
    ]
    batched = BatchedSimulator(nets, 0.1).run(1500.0, stimuli=stims, record=["*"], record_every=3)
    separate = [
        Simulator(n, 0.1).run(1500.0, record=["*"], stimuli=s, record_every=3)
        for n, s in zip(nets, stims, strict=True)
    ]
    _assert_equal(batched, separate)
    assert np.ptp(batched[3].V[:, 0]) > 1.0


def test_a_diverging_variant_stops_like_a_separate_run():
    nets = [compile_file(HC, {"delta": "0.1 mV"}) for _ in range(3)]
    bad = nets[1].nrn.copy()
    bad[2, 0] = bad[3, 0] = 1e308  # G_m·E_r + I_bias overflows to inf: V becomes NaN
    nets[1] = dataclasses.replace(nets[1], nrn=bad)
    batched = BatchedSimulator(nets).run(200.0)
    separate = _separate(nets, 200.0, [None] * 3)
    assert separate[1].nonfinite and not separate[0].nonfinite
    _assert_equal(batched, separate)


def test_structure_must_agree(tmp_path):
    a = compile_file(HC)
    other = compile_file(_dense_network(tmp_path))
    assert structure_difference(a, compile_file(HC, {"delta": "0.5 mV"})) == ""
    assert structure_difference(a, other) == "names"
    with pytest.raises(SNSError, match="differs from variant 0 in structure"):
        BatchedSimulator([a, other])
    swapped = dataclasses.replace(a, indptr=np.array([0, 0, 2]))
    assert structure_difference(a, swapped) == "indptr"


def test_shared_weights_are_stored_once_and_give_the_same_runs(tmp_path):
    net = compile_file(_dense_network(tmp_path))
    nets = []
    for j in range(5):
        nrn = net.nrn.copy()
        nrn[3] += 0.5 * j  # I_bias differs, the weights do not
        nets.append(dataclasses.replace(net, nrn=nrn, V0=net.V0 + j))
    b = BatchedSimulator(nets)
    assert b.syn_w.shape == (2, net.n_synapses, 1)
    batched = b.run(800.0, record=["*"])
    _assert_equal(batched, [Simulator(n).run(800.0, record=["*"]) for n in nets])
    assert np.max(np.abs(batched[0].V - batched[4].V)) > 0.5


def test_rows_longer_than_the_kernels_segment_length_agree_to_1e_12_mV(tmp_path):
    """Rows of 30 synapses: the serial kernel sums them per reversal potential (equal to a
    per-synapse sum to 1e-12 mV, its own docs), the batched kernel per synapse."""
    net = compile_file(_dense_network(tmp_path, k=30))
    assert max(np.diff(net.indptr)) == 30
    nets = [dataclasses.replace(net, syn_w=net.syn_w * f, V0=net.V0 + 3 * f) for f in (0.5, 1.0, 2.0)]
    batched = BatchedSimulator(nets).run(1000.0, record=["*"])
    _assert_equal(batched, [Simulator(n).run(1000.0, record=["*"]) for n in nets])
    assert np.max(np.abs(batched[0].V - batched[2].V)) > 1.0


def test_advance_with_external_currents_equals_separate_simulators():
    """advance(1) per step with per-variant I_ext (a plant's injection): as Simulator.advance."""
    nets = [compile_file(HC, {"delta": f"{d} mV"}) for d in (0.05, 0.2, 0.8)]
    b = BatchedSimulator(nets)
    sims = [Simulator(n) for n in nets]
    for step in range(3000):
        for k, sim in enumerate(sims):
            current = 2.0 * np.sin(0.003 * step * (k + 1))
            sim.I_ext[0] = current
            b.I_ext[k, 0] = current
            sim.advance(1)
        b.advance(1)
    np.testing.assert_array_equal(b.V, np.array([s.V for s in sims]))
    assert b.t == sims[0].t == 300.0


def test_initial_gates_given_in_the_network_are_used():
    net = compile_file(HC)
    if not hasattr(net, "nap_h0") or len(net.nap_h0) != 2:
        pytest.skip("this kernel has no initial gate states")
    nets = [
        dataclasses.replace(net, nap_h0=np.array([0.2, np.nan]), nap_m0=np.array([np.nan, 0.7])),
        dataclasses.replace(net, nap_h0=np.array([np.nan, 0.9]), nap_m0=np.array([0.1, np.nan])),
    ]
    b = BatchedSimulator(nets)
    sims = [Simulator(n) for n in nets]
    np.testing.assert_array_equal(b.h, np.array([s.h for s in sims]).T)
    assert b.h[0, 0] == 0.2 and b.h[1, 1] == 0.9
    _assert_equal(b.run(500.0), [s.run(500.0) for s in sims])


def test_the_sweep_batches_only_where_the_batched_kernel_pays(tmp_path, monkeypatch, batch_sizes):
    """sweep.runner: on rows longer than LONG_ROW, variants with weights of their own run
    separately and shared-weight batches need LONG_ROW_MIN_BATCH variants; batches of fewer than
    MIN_BATCH variants of a network of at least MIN_BATCH_SYNAPSES synapses run separately
    (benchmarks/kernel.py measured all these slower than separate runs); the rows are the same."""
    from sns_compiler.sweep import runner

    long_rows = compile_file(_dense_network(tmp_path, k=36))
    (tmp_path / "short").mkdir()
    short_rows = compile_file(_dense_network(tmp_path / "short", k=7))
    assert long_rows.n_synapses >= runner.MIN_BATCH_SYNAPSES
    assert max(np.diff(long_rows.indptr)) > runner.LONG_ROW >= max(np.diff(short_rows.indptr))
    sizes = batch_sizes
    job = runner.SweepJob(network="", measures=[], duration=5.0, units={}, net_params=[], record=["*"])

    def batches(net, k, own):
        sizes.clear()
        nets = [
            dataclasses.replace(net, syn_w=net.syn_w * (1 + 0.1 * j) if own else net.syn_w, V0=net.V0 + j)
            for j in range(k)
        ]
        built = [(j, {"j": float(j)}, n, [], 0.0) for j, n in enumerate(nets)]
        rows = runner._open_loop(job, [], built)
        assert [(r["variant"], r["status"]) for r in rows] == [(j, "ok") for j in range(k)]
        return list(sizes)

    big, small = runner.LONG_ROW_MIN_BATCH, runner.MIN_BATCH
    assert batches(long_rows, big, own=True) == []
    assert batches(long_rows, big, own=False) == [big]
    assert batches(long_rows, small, own=False) == []
    # the short-row network taken as one of at least MIN_BATCH_SYNAPSES synapses
    monkeypatch.setattr(runner, "MIN_BATCH_SYNAPSES", short_rows.n_synapses)
    assert batches(short_rows, small, own=True) == [small]
    assert batches(short_rows, small, own=False) == [small]
    assert batches(short_rows, small - 1, own=False) == []
    monkeypatch.setattr(runner, "MIN_BATCH_SYNAPSES", short_rows.n_synapses + 1)  # a smaller network
    assert batches(short_rows, 3, own=False) == [3]
