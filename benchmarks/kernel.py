"""Kernel benchmark: our numba CSR kernel against a dense numpy step and a scipy.sparse step.

All timings are taken in this one process and printed as ratios against the baselines run beside
them (the machine is noisy; no absolute time is asserted anywhere). Usage:

    python benchmarks/kernel.py [--sizes 100,1000,10000,100000] [--fan-in 100] [--quick]
                                [--blocked] [--batched]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

import sns_compiler as sns
from sns_compiler.compiler import compile_graph
from sns_compiler.graph import NetworkGraph

DT = 0.1


def random_graph(n: int, k: int, seed: int = 0) -> NetworkGraph:
    """N neurons, each with k distinct random presynaptic partners (inhibitory or excitatory)."""
    rng = np.random.default_rng(seed)
    k = min(k, n - 1)
    pre = np.empty(n * k, dtype=np.int64)
    for i in range(n):
        c = rng.choice(n - 1, size=k, replace=False)
        c[c >= i] += 1
        c.sort()
        pre[i * k : (i + 1) * k] = c
    post = np.repeat(np.arange(n, dtype=np.int64), k)
    E_r = np.full(n, -60.0)
    E_syn = np.where(rng.random(n * k) < 0.5, -100.0, 0.0)
    nb = {
        "C": np.full(n, 5.0),
        "G_m": np.ones(n),
        "E_r": E_r,
        "I_bias": rng.uniform(0, 20, n),
        "R": np.full(n, 20.0),
        "V0": E_r.copy(),
    }
    nap = {
        f: np.full(n, np.nan) for f in ("G_Na", "E_Na", "S_m", "E_m", "K_m", "S_h", "E_h", "K_h", "tau_h_max")
    }
    S = n * k
    return NetworkGraph(
        names=[f"n{i}" for i in range(n)],
        neurons=nb,
        nap=nap,
        neuron_type=["b"] * n,
        neuron_instance=[""] * n,
        neuron_loc=[""] * n,
        pre=pre,
        post=post,
        syn={
            "g_max": rng.uniform(0.0, 0.01, S),
            "E_syn": E_syn,
            "E_lo": np.full(S, -60.0),
            "E_hi": np.full(S, -40.0),
        },
        syn_type=np.zeros(S, dtype=np.int32),
        syn_stmt=np.zeros(S, dtype=np.int32),
        syn_type_names=["s"],
        syn_stmt_locs=[""],
        instances={},
        inputs={},
        stimuli=[],
        record=[],
    )


def best_of(fn, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_ours(g: NetworkGraph, steps: int, compact: bool = False) -> float:
    net = compile_graph(g, compact=compact)
    sim = sns.Simulator(net, DT)
    sim.advance(2)  # JIT / cache load
    return steps / best_of(lambda: sim.advance(steps))


def bench_blocked(g: NetworkGraph, steps: int, repeats: int = 5) -> tuple[int, float, float, float]:
    """The long rows' one-block layout against the column-blocked one (the automatic block size),
    on one network in this process: (blocks, one-block steps/s, blocked steps/s, max |ΔV| mV),
    CPU time of this thread, the two alternated, best of ``repeats``."""
    net = compile_graph(g)
    one = sns.Simulator(net, DT)
    one.block_classes = max(net.cls_pre.shape[0], 1)  # one block: the per-segment loops
    one.reload_arrays()
    blk = sns.Simulator(net, DT)
    n_blk = blk._net_arrays.blk_sl.shape[0] - 1
    one.advance(2)
    blk.advance(2)
    best = [float("inf"), float("inf")]
    for _ in range(repeats):
        for j, sim in enumerate((one, blk)):
            t0 = time.thread_time()
            sim.advance(steps)
            best[j] = min(best[j], time.thread_time() - t0)
    return n_blk, steps / best[0], steps / best[1], float(np.max(np.abs(one.V - blk.V)))


def dense_step_factory(g: NetworkGraph):
    """The SNS-Toolbox numpy way: N×N matrices of g, E_syn, E_lo, E_hi, full clip every step."""
    n = g.n_neurons
    Gmax = np.zeros((n, n))
    Es = np.zeros((n, n))
    Elo = np.zeros((n, n))
    Ehi = np.ones((n, n))
    Gmax[g.post, g.pre] = g.syn["g_max"]
    Es[g.post, g.pre] = g.syn["E_syn"]
    Elo[g.post, g.pre] = g.syn["E_lo"]
    Ehi[g.post, g.pre] = g.syn["E_hi"]
    nb = g.neurons
    V = nb["V0"].copy()

    def step() -> None:
        nonlocal V
        Gs = np.clip(Gmax * (V[None, :] - Elo) / (Ehi - Elo), 0, Gmax)
        G = nb["G_m"] + Gs.sum(axis=1)
        I = nb["G_m"] * nb["E_r"] + (Gs * Es).sum(axis=1) + nb["I_bias"]
        Vinf = I / G
        V = Vinf + (V - Vinf) * np.exp(-G * DT / nb["C"])

    return step


def scipy_step_factory(g: NetworkGraph):
    """scipy.sparse, factored: activation per presynaptic neuron, two SpMVs per step."""
    n = g.n_neurons
    G = sp.csr_matrix((g.syn["g_max"], (g.post, g.pre)), shape=(n, n))
    GE = sp.csr_matrix((g.syn["g_max"] * g.syn["E_syn"], (g.post, g.pre)), shape=(n, n))
    nb = g.neurons
    V = nb["V0"].copy()

    def step() -> None:
        nonlocal V
        a = np.clip((V - nb["E_r"]) / nb["R"], 0, 1)
        Gt = nb["G_m"] + G @ a
        It = nb["G_m"] * nb["E_r"] + GE @ a + nb["I_bias"]
        Vinf = It / Gt
        V = Vinf + (V - Vinf) * np.exp(-Gt * DT / nb["C"])

    return step


def bench_py(step, steps: int) -> float:
    step()

    def loop() -> None:
        for _ in range(steps):
            step()

    return steps / best_of(loop)


def bench_call_overhead() -> tuple[float, float]:
    """Seconds per Simulator.advance(1) call and per raw kernel step, 10-neuron network."""
    g = random_graph(10, 3)
    net = compile_graph(g)
    sim = sns.Simulator(net, DT)
    sim.advance(1)
    n = 50_000

    def calls() -> None:
        for _ in range(n):
            sim.advance(1)

    per_call = best_of(calls) / n
    per_step = best_of(lambda: sim.advance(n)) / n
    return per_call, per_step


def bench_compile_from_file(n: int = 10_000, k: int = 100) -> tuple[float, float, int]:
    """Wall time to load+validate+flatten+compile a YAML network whose 1e6 synapses are in a .npy."""
    g = random_graph(n, k, seed=3)
    with tempfile.TemporaryDirectory() as d:
        pairs = np.column_stack([g.pre, g.post]).astype(np.int32)
        np.save(Path(d) / "pairs.npy", pairs)
        (Path(d) / "big.yaml").write_text(f"""version: 1
neuron_types:
  nrn: {{C: "5 nF", G_m: "1 uS", E_r: "-60 mV"}}
synapse_types:
  inh: {{dE: "-40 mV", g_max: "0.005 uS"}}
neurons:
  pop: {{type: nrn, count: {n}}}
synapses:
  - {{from: pop, to: pop, type: inh, pattern: {{file: pairs.npy}}}}
""")
        t0 = time.perf_counter()
        graph = sns.load_graph(Path(d) / "big.yaml")
        t1 = time.perf_counter()
        net = compile_graph(graph)
        t2 = time.perf_counter()
        net.save(Path(d) / "big.snsc")
        t3 = time.perf_counter()
        sns.CompiledNetwork.load(Path(d) / "big.snsc")
        t4 = time.perf_counter()
        print(
            f"    load+flatten {t1 - t0:.3f} s, compile {t2 - t1:.3f} s, save {t3 - t2:.3f} s, "
            f"reload {t4 - t3:.3f} s"
        )
        return t2 - t0, t4 - t3, net.n_synapses


def bench_parallel(g: NetworkGraph, steps: int, threads: int = 2) -> tuple[float, float]:
    """Serial kernel against the opt-in parallel kernel (``Simulator(threads=2)``, OpenMP pinned)."""
    net = compile_graph(g)
    ser = sns.Simulator(net, DT)
    par = sns.Simulator(net, DT, threads=threads)
    ser.advance(2)
    par.advance(2)
    return steps / best_of(lambda: ser.advance(steps)), steps / best_of(lambda: par.advance(steps))


def _variants(net, k: int, seed: int = 7, weights: bool = True) -> list:
    """``k`` value-only variants of a compiled network (same structure): bias, G_Na and (with
    ``weights``) the synaptic weights."""
    import dataclasses

    rng = np.random.default_rng(seed)
    out = []
    for j in range(k):
        nrn = net.nrn.copy()
        nrn[3] = nrn[3] * rng.uniform(0.9, 1.1, net.n_neurons) + (0.01 * j if j else 0.0)
        nap = net.nap_par.copy()
        if nap.shape[1]:
            nap[0] *= rng.uniform(0.98, 1.02, nap.shape[1])
        w = net.syn_w * rng.uniform(0.9, 1.1) if weights else net.syn_w
        out.append(dataclasses.replace(net, nrn=nrn, nap_par=nap, syn_w=w))
    return out


def bench_batched(
    net,
    label: str,
    ks: tuple[int, ...],
    duration: float,
    record: list[str],
    weights: bool = True,
    repeats: int = 1,
) -> list[str]:
    """Variants per second (CPU time, best of ``repeats``): K separate ``Simulator.run`` against
    one ``BatchedSimulator`` run of the K variants (the results compared)."""
    from sns_compiler.kernel_batched import BatchedSimulator

    lines = []
    warm = _variants(net, 2)
    BatchedSimulator(warm).run(2 * DT, record=record)
    sns.Simulator(warm[0], DT).run(2 * DT, record=record)
    for k in ks:
        nets = _variants(net, k, weights=weights)
        t_sep = t_bat = float("inf")
        for _ in range(repeats):
            c0 = time.process_time()
            sep = [sns.Simulator(n, DT).run(duration, record=record) for n in nets]
            c1 = time.process_time()
            bat = BatchedSimulator(nets, DT).run(duration, record=record)
            c2 = time.process_time()
            t_sep, t_bat = min(t_sep, c1 - c0), min(t_bat, c2 - c1)
        diff = max(float(np.max(np.abs(a.V - b.V))) for a, b in zip(sep, bat, strict=True))
        vs, vb = k / t_sep, k / t_bat
        lines.append(
            f"{label:>26} {k:>4} {duration:>7.0f} {vs:12.1f} {vb:12.1f} {vb / vs:7.2f}x   {diff:.1e}"
        )
        print(lines[-1], flush=True)
    return lines


def bench_step_calls(net, ks: tuple[int, ...], steps: int = 2000) -> None:
    """One step per call, as a plant stepped alongside needs (closed loop, Harness plants): K
    ``Simulator.advance(1)`` calls per step against one ``BatchedSimulator.advance(1)``."""
    from sns_compiler.kernel_batched import BatchedSimulator

    for k in ks:
        nets = _variants(net, k)
        sims = [sns.Simulator(n, DT) for n in nets]
        b = BatchedSimulator(nets, DT)
        for sim in sims:
            sim.advance(1)
        b.advance(1)
        c0 = time.process_time()
        for _ in range(steps):
            for sim in sims:
                sim.advance(1)
        c1 = time.process_time()
        for _ in range(steps):
            b.advance(1)
        c2 = time.process_time()
        diff = float(np.max(np.abs(b.V - np.array([sim.V for sim in sims]))))
        sep, bat = k * steps / (c1 - c0), k * steps / (c2 - c1)
        print(
            f"{'CPG, one step per call':>26} {k:>4} {steps * DT:>7.0f} {sep / 1e3:10.1f} k "
            f"{bat / 1e3:10.1f} k "
            f"{bat / sep:7.2f}x   {diff:.1e}   (variant-steps per second)"
        )


def bench_sweep_pipeline(path: str, k: int, duration: float) -> tuple[float, float]:
    """Variants per second of the whole open-loop path (build each variant, run, measure a
    period), CPU time: as ``sns run --param`` does it (elaborate + compile + Simulator per variant)
    against ``sns sweep`` (value-only changes of one compiled network + the batched kernel)."""
    from sns_compiler.kernel_batched import BatchedSimulator
    from sns_compiler.sweep.measures import result_of

    deltas = np.geomspace(0.05, 1.0, k)
    c0 = time.process_time()
    for d in deltas:
        net = sns.compile_file(path, {"delta": f"{float(d)!r} mV"})
        result_of(net, sns.Simulator(net, DT).run(duration)).period("hc.left")
    c1 = time.process_time()
    from sns_compiler.provenance import apply_values

    base = sns.compile_file(path)
    nets = [apply_values(base, {"delta": f"{float(d)!r} mV"}) for d in deltas]
    for net, rec in zip(nets, BatchedSimulator(nets, DT).run(duration), strict=True):
        result_of(net, rec).period("hc.left")
    c2 = time.process_time()
    return k / (c1 - c0), k / (c2 - c1)


def sweep_rule_lines() -> None:
    """The measurements behind sns_compiler.sweep.runner's batching rule (WEIGHT_BYTES,
    OWN_WEIGHT_ROW, MIN_BATCH): own weights on rows of 10 and 30 synapses, small batches."""
    print("the sweep's batching rule (sns_compiler/sweep/runner.py), 50 ms runs, best of 3:")
    for n, fan, ks in ((100, 10, (8, 16, 64)), (1000, 10, (8, 16, 32, 64)), (1000, 30, (8, 64))):
        net = compile_graph(random_graph(n, fan, seed=5))
        bench_batched(net, f"{n * fan:.0e} syn (rows of {fan}), own w", ks, 50.0, ["n0", "n1"], repeats=3)
    for n, fan in ((100, 10), (1000, 10), (1000, 100)):
        net = compile_graph(random_graph(n, fan, seed=5))
        label = f"{n * fan:.0e} syn (rows of {fan}), shared"
        bench_batched(net, label, (2, 4, 8, 16, 32), 50.0, ["n0", "n1"], weights=False, repeats=3)


def batched_section(quick: bool = False) -> None:
    """The batched kernel against K separate Simulator runs: the CPG and a 1e5-synapse network."""
    root = Path(__file__).resolve().parents[1]
    hc = str(root / "networks" / "examples" / "half_center.yaml")
    print(
        "batched kernel (sns_compiler.kernel_batched): variants per second of CPU time, "
        "K separate Simulator.run vs one BatchedSimulator.run; max |ΔV| between them"
    )
    print(
        f"{'network':>26} {'K':>4} {'ms':>7} {'separate/s':>12} {'batched/s':>12} {'ratio':>8}   max|ΔV| mV"
    )
    cpg = sns.compile_file(hc)
    for duration in (100.0, 1000.0) if not quick else (100.0,):
        bench_batched(cpg, "CPG (2 NaP, 2 syn)", (1, 8, 64), duration, ["*"], repeats=3)
    bench_step_calls(cpg, (1, 8, 64) if not quick else (8,), 2000 if not quick else 200)
    big = compile_graph(random_graph(1000, 100, seed=5))
    ks = (1, 8, 64) if not quick else (1, 8)
    bench_batched(big, "1e5 syn, weights vary", ks, 20.0 if not quick else 5.0, ["n0", "n1"])
    bench_batched(big, "1e5 syn, weights shared", ks, 20.0 if not quick else 5.0, ["n0", "n1"], weights=False)
    if not quick:
        sweep_rule_lines()
    k = 64 if not quick else 8
    sep, bat = bench_sweep_pipeline(hc, k, 1000.0)
    print(
        f"whole open-loop path, CPG, K = {k}, 1 s each (build + run + period): {sep:.1f} variants/s "
        f"elaborating each and one Simulator each, {bat:.1f} with value-only changes and the batched kernel "
        f"({bat / sep:.2f}x)"
    )


def blocked_section(sizes: list[int], fan_in: int, quick: bool = False) -> None:
    """One line per network of at least 1e4 neurons: :func:`bench_blocked`."""
    print(
        "long rows (> 16 synapses): one block vs the column-blocked layout (kernel.class_blocks), "
        "1 thread, CPU time, best of 5"
    )
    for n in [x for x in sizes if x >= 10000]:
        g = random_graph(n, fan_in)
        S = g.n_synapses
        steps = int(max(5, min(20000, (1e8 if not quick else 2e7) / S)))
        n_blk, one, blk, diff = bench_blocked(g, steps)
        print(
            f"{n:>8} one block {one:9.1f} ({one * S / 1e9:.3f} Gsyn/s)  {max(n_blk, 1)} blocks "
            f"{blk:9.1f} ({blk * S / 1e9:.3f} Gsyn/s)  ratio {blk / one:5.2f}x  max|ΔV| {diff:.1e} mV",
            flush=True,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="100,1000,10000,100000")
    ap.add_argument("--fan-in", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="fewer steps (for CI smoke runs)")
    ap.add_argument("--batched", action="store_true", help="only the batched-kernel section")
    ap.add_argument("--blocked", action="store_true", help="only the column-blocked layout's lines")
    args = ap.parse_args()
    if args.batched:
        batched_section(args.quick)
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    if args.blocked:
        blocked_section(sizes, args.fan_in, args.quick)
        return
    print(f"kernel benchmark: {args.fan_in} synapses per neuron, dt = {DT} ms, float64, 1 thread")
    print(
        f"{'N':>8} {'synapses':>10} {'ours steps/s':>13} {'Gsyn/s':>7} {'dense np':>10} {'ratio':>7} "
        f"{'scipy':>9} {'ratio':>6}"
    )
    for n in sizes:
        g = random_graph(n, args.fan_in)
        S = g.n_synapses
        budget = 2e8 if not args.quick else 2e7
        steps = int(max(5, min(20000, budget / max(S, 1))))
        ours = bench_ours(g, steps)
        dense = None
        if n <= 3000:
            dense = bench_py(dense_step_factory(g), max(3, min(steps // 10, 2000)))
        sci = bench_py(scipy_step_factory(g), max(3, steps // 5))
        dtxt = f"{dense:10.1f} {ours / dense:6.1f}x" if dense else f"{'(N×N too big)':>17}"
        print(f"{n:>8} {S:>10} {ours:13.1f} {ours * S / 1e9:7.3f} {dtxt} {sci:9.1f} {ours / sci:5.1f}x")
    blocked_section(sizes, args.fan_in, args.quick)
    print("compact layout (compile_graph(compact=True): float32 weights, 12 B/synapse), 1 thread")
    for n in [x for x in sizes if x >= 10000]:
        g = random_graph(n, args.fan_in)
        steps = int(max(5, min(20000, (2e8 if not args.quick else 2e7) / g.n_synapses)))
        f64, f32 = bench_ours(g, steps), bench_ours(g, steps, compact=True)
        print(
            f"{n:>8} float64 {f64:10.1f} ({f64 * g.n_synapses / 1e9:.3f} Gsyn/s)  compact {f32:10.1f} "
            f"({f32 * g.n_synapses / 1e9:.3f} Gsyn/s)  ratio {f32 / f64:5.2f}x"
        )
    print("opt-in parallel kernel (Simulator(threads=2), OpenMP): serial vs parallel steps/s")
    for n in [x for x in sizes if x >= 1000]:
        g = random_graph(n, args.fan_in)
        steps = int(max(5, min(20000, (2e8 if not args.quick else 2e7) / g.n_synapses)))
        ser, par = bench_parallel(g, steps)
        print(f"{n:>8} serial {ser:10.1f}  parallel {par:10.1f}  ratio {par / ser:5.2f}x")
    per_call, per_step = bench_call_overhead()
    print(
        f"one step() call on a 10-neuron network: {per_call * 1e6:.2f} µs per call "
        f"({per_step * 1e6:.3f} µs of that is the step itself inside one many-step call)"
    )
    total, reload, S = bench_compile_from_file()
    print(
        f"compile a {S:.0e}-synapse network from its YAML + .npy file: {total:.2f} s "
        f"(reload of the compiled file {reload:.2f} s; SNS-Toolbox reported 102 s for 1e4 synapses)"
    )
    batched_section(args.quick)


if __name__ == "__main__":
    main()
