"""Compiler: CSR layout, contiguous instance numbering, persistence, graph views, sources hash."""

from __future__ import annotations

import json
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.compiler import CompiledNetwork
from sns_compiler.errors import SNSError
from sns_compiler.graph import NetworkGraph


def test_csr_rows_are_grouped_by_postsynaptic_neuron():
    g = sns.load_graph("networks/examples/two_channels.yaml")
    net = sns.compile_graph(g)
    assert net.indptr[0] == 0 and net.indptr[-1] == g.n_synapses
    for i in range(g.n_neurons):
        rows = range(net.indptr[i], net.indptr[i + 1])
        expected = sorted(int(p) for p, q in zip(g.pre, g.post) if q == i)
        got = sorted(int(net.cls_pre[net.syn_cls[s]]) for s in rows)
        assert got == expected
    # one activation class per distinct (pre, E_lo, E_hi)
    assert net.cls_pre.shape[0] == len(set(zip(g.pre.tolist(), g.syn["E_lo"], g.syn["E_hi"])))


def test_instances_are_numbered_contiguously():
    g = sns.load_graph("networks/examples/two_channels.yaml")
    for path, info in g.instances.items():
        members = [
            i for i, inst in enumerate(g.neuron_instance) if inst == path or inst.startswith(path + ".")
        ]
        assert members == list(range(info.first, info.stop)), path


def test_save_and_load_round_trip_without_pickle(tmp_path):
    net = sns.compile_file("networks/examples/half_center.yaml")
    p = tmp_path / "hc.snsc"
    net.save(p)
    back = CompiledNetwork.load(p)
    assert back.names == net.names
    for k in ("nrn", "cls_par", "indptr", "syn_w", "nap_par", "V0"):
        np.testing.assert_array_equal(getattr(back, k), getattr(net, k))
    assert back.meta["sources"] == net.meta["sources"]
    assert all(len(h) == 64 for h in back.meta["sources"].values())
    with np.load(p, allow_pickle=False) as z:  # readable with pickle disabled
        assert "meta" in z.files
    r1 = sns.Simulator(net, 0.1).run(500.0)
    r2 = sns.Simulator(back, 0.1).run(500.0)
    assert np.array_equal(r1.V, r2.V)


def test_source_hash_changes_with_the_source(write):
    p = write("version: 1\nneurons:\n  a: {}\n")
    h1 = sns.compile_file(p).meta["sources"]
    p.write_text("version: 1\nneurons:\n  a: {C: '6 nF'}\n")
    h2 = sns.compile_file(p).meta["sources"]
    assert list(h1.values()) != list(h2.values())


def test_loading_a_non_network_file_is_a_clear_error(tmp_path):
    p = tmp_path / "x.snsc"
    with open(p, "wb") as fh:
        np.savez(fh, a=np.zeros(3))
    with pytest.raises(SNSError, match="not a compiled network"):
        CompiledNetwork.load(p)


def test_networkx_view_and_round_trip():
    g = sns.load_graph("networks/examples/half_center.yaml")
    G = g.to_networkx()
    assert isinstance(G, nx.MultiDiGraph)
    assert set(G.nodes) == {"hc.left", "hc.right"}
    assert G.nodes["hc.left"]["instance"] == "hc"
    assert G.nodes["hc.left"]["nap"]["G_Na"] == pytest.approx(1.0485, abs=1e-4)
    ((_, d),) = G.get_edge_data("hc.left", "hc.right").items()
    assert d["E_syn"] == pytest.approx(-100.0)
    assert G.graph["instances"]["hc"]["template"] == "half_center"
    g2 = NetworkGraph.from_networkx(G)
    n1, n2 = sns.compile_graph(g), sns.compile_graph(g2)
    r1 = sns.Simulator(n1, 0.1).run(300.0)
    r2 = sns.Simulator(n2, 0.1).run(300.0)
    assert np.array_equal(r1.V, r2.V)


def test_editing_the_networkx_graph_changes_the_compiled_network():
    g = sns.load_graph("networks/examples/transmission.yaml")
    G = g.to_networkx()
    for _, _, d in G.edges(data=True):
        d["g_max"] = 0.0
    net = sns.compile_graph(NetworkGraph.from_networkx(G))
    sim = sns.Simulator(net, 0.1)
    sim.I_ext[net.neuron_index("pre")] = 20.0
    sim.advance(2000)
    assert sim.V[net.neuron_index("post")] == pytest.approx(-60.0)


def test_unknown_neuron_name_suggests():
    net = sns.compile_file("networks/examples/half_center.yaml")
    with pytest.raises(SNSError, match="did you mean 'hc.left'"):
        net.neuron_index("hc.lefft")


def test_compile_never_builds_dense_matrices(write):
    # 20 000 neurons in a ring: a dense N×N float64 matrix would need 3.2 GB.
    n = 20000
    pairs = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    np.save(write("", "ring.npy").with_suffix(".npy"), pairs)
    p = write(f"""version: 1
synapse_types:
  s: {{dE: "-40 mV", g_max: "0.1 uS"}}
neurons:
  r: {{count: {n}}}
synapses:
  - {{from: r, to: r, type: s, pattern: {{file: ring.npy}}}}
""")
    import tracemalloc

    tracemalloc.start()
    net = sns.compile_file(p)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert net.n_synapses == n
    assert peak < 200e6


def test_cli_compile_and_run_from_snsc(tmp_path):
    out = tmp_path / "hc.snsc"
    run = [sys.executable, "-m", "sns_compiler.cli"]
    r = subprocess.run(
        run + ["compile", "networks/examples/half_center.yaml", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        run + ["run", str(out), "--duration", "200ms", "--out", str(tmp_path / "r.npz")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "real-time factor" in r.stdout
    r = subprocess.run(
        run + ["inspect", "networks/examples/half_center.yaml", "--json"], capture_output=True, text=True
    )
    assert json.loads(r.stdout)["neurons"] == 2


def test_compact_layout_agrees_with_float64(write):
    from test_reference_crosscheck import NET

    g = sns.load_graph(write(NET))
    full, small = sns.compile_graph(g), sns.compile_graph(g, compact=True)
    assert small.syn_w.dtype == np.float32 and small.syn_w.nbytes * 2 == full.syn_w.nbytes
    stim = [{"input": "drive", "kind": "constant", "value": 6.0}]
    a = sns.Simulator(full, 0.2).run(400.0, stimuli=stim)
    b = sns.Simulator(small, 0.2).run(400.0, stimuli=stim)
    assert 0 < np.max(np.abs(a.V - b.V)) < 1e-3  # mV: float32 weights, float64 sums
