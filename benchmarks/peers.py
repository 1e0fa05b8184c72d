"""This project's kernel against the other simulators of non-spiking networks that are installed.

The same random networks (N neurons, 100 distinct random presynaptic partners each, graded
synapses E_lo = E_r, E_hi = E_r + 20 mV, E_syn −100 or 0 mV, random g_max and V0, dt = 0.1 ms)
run on every peer found: Brian2 (runtime, cython or numpy target, and cpp_standalone), SNS-Toolbox
(numpy, torch and sparse backends) and a scipy.sparse step. Each peer runs in a process of its own
(``--worker``). Reported per peer and size: build time (description to first step), per-step cost
(wall and CPU), Gsyn/s, the ratio of its step to ours, and agreement: the state after 20 steps is
compared with this project's (exponential-Euler peers; 1e-12 mV is asked) or with a numpy
forward-Euler reference (forward-Euler peers: SNS-Toolbox). Per-call cost: one step per call on a
10-neuron network. The peers are optional (``pip install 'sns-compiler[peers]'``); the tests never
need them. Usage::

    nice -n 10 python benchmarks/peers.py [--sizes 100,1000,10000,100000] [--peers scipy,brian2-runtime]
        [--json out/peers.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

DT = 0.1  # ms
FAN_IN = 100
CHECK_STEPS = 20
E_R, R_MV, I_B, C_NF, G_M = -60.0, 20.0, 10.0, 5.0, 1.0
PEERS = (
    "ours",
    "scipy.sparse",
    "brian2-runtime",
    "brian2-standalone",
    "snstoolbox-numpy",
    "snstoolbox-torch",
    "snstoolbox-sparse",
)
#: largest N each peer is run at (dense N×N matrices: SNS-Toolbox; C++ build memory: Brian2)
MAX_N = {"snstoolbox-numpy": 1000, "snstoolbox-torch": 1000, "snstoolbox-sparse": 1000}
EXP_EULER = {"ours", "scipy.sparse", "brian2-runtime", "brian2-standalone"}


# ---------------------------------------------------------------------------- the networks
def make_network(n: int, k: int = FAN_IN, seed: int = 0) -> dict[str, np.ndarray]:
    """Arrays of one random network (units: mV, nA, µS, nF)."""
    rng = np.random.default_rng(seed + n)
    k = min(k, n - 1)
    pre = np.empty(n * k, dtype=np.int64)
    for i in range(n):
        c = rng.choice(n - 1, size=k, replace=False)
        c[c >= i] += 1
        c.sort()
        pre[i * k : (i + 1) * k] = c
    post = np.repeat(np.arange(n, dtype=np.int64), k)
    return {
        "pre": pre,
        "post": post,
        "g": rng.uniform(0.0, 1.0 / k, n * k),
        "Es": np.where(rng.random(n * k) < 0.5, -100.0, 0.0),
        "V0": E_R + rng.uniform(0.0, 25.0, n),
    }


def fwd_euler_reference(net: dict[str, np.ndarray], steps: int) -> np.ndarray:
    """V after ``steps`` forward-Euler steps, numpy (float64)."""
    import scipy.sparse as sp

    n = len(net["V0"])
    G = sp.csr_matrix((net["g"], (net["post"], net["pre"])), shape=(n, n))
    GE = sp.csr_matrix((net["g"] * net["Es"], (net["post"], net["pre"])), shape=(n, n))
    V = net["V0"].copy()
    for _ in range(steps):
        a = np.clip((V - E_R) / R_MV, 0.0, 1.0)
        V = V + DT / C_NF * (-G_M * (V - E_R) + I_B + GE @ a - V * (G @ a))
    return V


# ---------------------------------------------------------------------------- the peers
def _ours(net: dict[str, np.ndarray], steps: int, percall: bool) -> dict[str, Any]:
    import sns_compiler as sns
    from sns_compiler.compiler import compile_graph

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from kernel import random_graph  # the NetworkGraph layout of benchmarks/kernel.py

    n = len(net["V0"])
    t0 = time.perf_counter()
    g = random_graph(2, 1)  # a template graph, filled with this network's arrays below
    g = _graph_of(g, net)
    cn = compile_graph(g)
    sim = sns.Simulator(cn, DT)
    sim.advance(1)
    build = time.perf_counter() - t0
    sim.reset()
    sim.advance(CHECK_STEPS)
    v_check = np.asarray(sim.V).copy()
    wall, cpu = _timed(lambda: sim.advance(steps))
    out = {
        "build_s": build,
        "step_s": wall / steps,
        "cpu_step_s": cpu / steps,
        "V": v_check,
        "n": n,
        "version": sns.__version__ if hasattr(sns, "__version__") else "0.1.0",
    }
    if percall:
        small = sns.Simulator(compile_graph(_graph_of(random_graph(2, 1), make_network(10, 3))), DT)
        small.advance(1)
        reps = 20000
        w, _ = _timed(lambda: [small.advance(1) for _ in range(reps)])
        out["call_s"] = w / reps
    return out


def _graph_of(template: Any, net: dict[str, np.ndarray]) -> Any:
    """A NetworkGraph like benchmarks/kernel.py's random_graph, with this network's arrays."""
    import dataclasses

    n, S = len(net["V0"]), len(net["pre"])
    nb = {
        "C": np.full(n, C_NF),
        "G_m": np.full(n, G_M),
        "E_r": np.full(n, E_R),
        "I_bias": np.full(n, I_B),
        "R": np.full(n, R_MV),
        "V0": net["V0"].copy(),
    }
    nap = {f: np.full(n, np.nan) for f in template.nap}
    syn = {
        "g_max": net["g"].copy(),
        "E_syn": net["Es"].copy(),
        "E_lo": np.full(S, E_R),
        "E_hi": np.full(S, E_R + R_MV),
    }
    changes: dict[str, Any] = dict(
        names=[f"n{i}" for i in range(n)],
        neurons=nb,
        nap=nap,
        neuron_type=["b"] * n,
        neuron_instance=[""] * n,
        neuron_loc=[""] * n,
        pre=net["pre"].copy(),
        post=net["post"].copy(),
        syn=syn,
        syn_type=np.zeros(S, dtype=np.int32),
        syn_stmt=np.zeros(S, dtype=np.int32),
    )
    return dataclasses.replace(template, **changes)


def _scipy(net: dict[str, np.ndarray], steps: int, percall: bool) -> dict[str, Any]:
    import scipy
    import scipy.sparse as sp

    def build(nw):
        n = len(nw["V0"])
        G = sp.csr_matrix((nw["g"], (nw["post"], nw["pre"])), shape=(n, n))
        GE = sp.csr_matrix((nw["g"] * nw["Es"], (nw["post"], nw["pre"])), shape=(n, n))
        state = {"V": nw["V0"].copy()}

        def step():
            V = state["V"]
            a = np.clip((V - E_R) / R_MV, 0.0, 1.0)
            Gt = G_M + G @ a
            It = G_M * E_R + GE @ a + I_B
            Vinf = It / Gt
            state["V"] = Vinf + (V - Vinf) * np.exp(-Gt * DT / C_NF)

        return step, state

    t0 = time.perf_counter()
    step, state = build(net)
    step()
    b = time.perf_counter() - t0
    state["V"] = net["V0"].copy()
    for _ in range(CHECK_STEPS):
        step()
    v = state["V"].copy()
    wall, cpu = _timed(lambda: [step() for _ in range(steps)])
    out = {
        "build_s": b,
        "step_s": wall / steps,
        "cpu_step_s": cpu / steps,
        "V": v,
        "version": scipy.__version__,
    }
    if percall:
        s2, _ = build(make_network(10, 3))
        w, _ = _timed(lambda: [s2() for _ in range(5000)])
        out["call_s"] = w / 5000
    return out


_BRIAN_EQS = """
dv/dt = (GmEr + Is + Ib - (Gm + gs) * v) / C / ms : 1
gs : 1
Is : 1
"""
_BRIAN_SYN = """
g : 1 (constant)
gE : 1 (constant)
gs_post = g * clip((v_pre - Elo) / (Ehi - Elo), 0, 1) : 1 (summed)
Is_post = gE * clip((v_pre - Elo) / (Ehi - Elo), 0, 1) : 1 (summed)
"""


def _brian_objects(b2: Any, nw: dict[str, np.ndarray]) -> tuple[Any, Any]:
    n = len(nw["V0"])
    ns = {"GmEr": G_M * E_R, "Ib": I_B, "Gm": G_M, "C": C_NF, "Elo": E_R, "Ehi": E_R + R_MV}
    grp = b2.NeuronGroup(n, _BRIAN_EQS, method="exponential_euler", namespace=ns)
    grp.v = nw["V0"]
    syn = b2.Synapses(grp, grp, _BRIAN_SYN, namespace=ns)
    syn.connect(i=nw["pre"], j=nw["post"])
    syn.g = nw["g"]
    syn.gE = nw["g"] * nw["Es"]
    return grp, syn


def _brian_runtime(net: dict[str, np.ndarray], steps: int, percall: bool) -> dict[str, Any]:
    import brian2 as b2

    b2.prefs.codegen.target = "cython"
    try:
        import Cython  # noqa: F401
    except ImportError:
        b2.prefs.codegen.target = "numpy"
    b2.defaultclock.dt = DT * b2.ms
    t0 = time.perf_counter()
    grp, syn = _brian_objects(b2, net)
    nw = b2.Network(grp, syn)
    nw.run(CHECK_STEPS * DT * b2.ms)  # the first run generates and compiles the code
    b = time.perf_counter() - t0
    v_check = np.asarray(grp.v[:]).copy()
    wall, cpu = _timed(lambda: nw.run(steps * DT * b2.ms))
    out = {
        "build_s": b,
        "step_s": wall / steps,
        "cpu_step_s": cpu / steps,
        "V": v_check,
        "version": f"{b2.__version__} ({b2.prefs.codegen.target})",
    }
    if percall:
        g2, s2 = _brian_objects(b2, make_network(10, 3))
        n2 = b2.Network(g2, s2)
        n2.run(DT * b2.ms)
        w, _ = _timed(lambda: [n2.run(DT * b2.ms) for _ in range(20)])
        out["call_s"] = w / 20
    return out


def _brian_standalone(net: dict[str, np.ndarray], steps: int, percall: bool) -> dict[str, Any]:
    import brian2 as b2

    with tempfile.TemporaryDirectory() as d:
        b2.set_device("cpp_standalone", directory=d, build_on_run=False)
        b2.defaultclock.dt = DT * b2.ms
        grp, syn = _brian_objects(b2, net)
        mon = b2.StateMonitor(grp, "v", record=True, dt=CHECK_STEPS * DT * b2.ms, when="start")
        b2.run((CHECK_STEPS + steps) * DT * b2.ms)
        t0 = time.perf_counter()
        b2.device.build(directory=d, compile=True, run=False)
        b = time.perf_counter() - t0
        import resource

        def child_cpu() -> float:
            r = resource.getrusage(resource.RUSAGE_CHILDREN)
            return r.ru_utime + r.ru_stime

        c0 = child_cpu()
        t1 = time.perf_counter()
        b2.device.run(directory=d)
        wall_all = time.perf_counter() - t1
        cpu_all = child_cpu() - c0  # the whole standalone process: loading its arrays and the run
        run_s = float(getattr(b2.device, "_last_run_time", wall_all))
        v = np.asarray(mon.v[:, 1]).copy()
    total = CHECK_STEPS + steps
    return {
        "build_s": b,
        "step_s": run_s / total,
        "cpu_step_s": cpu_all / total,
        "V": v,
        "version": f"{b2.__version__} (cpp_standalone)",
    }


def _snstoolbox(backend: str):
    def run(net: dict[str, np.ndarray], steps: int, percall: bool) -> dict[str, Any]:
        import torch
        from sns_toolbox.connections import NonSpikingMatrixConnection
        from sns_toolbox.networks import Network
        from sns_toolbox.neurons import NonSpikingNeuron

        torch.set_num_threads(1)

        def build(nw):
            n = len(nw["V0"])
            gmax = np.zeros((n, n))
            es = np.zeros((n, n))
            gmax[nw["post"], nw["pre"]] = nw["g"]
            es[nw["post"], nw["pre"]] = nw["Es"]
            lo, hi = np.full((n, n), E_R), np.full((n, n), E_R + R_MV)
            # numpy matrices for every backend (the toolbox's own checks call numpy on them; the
            # torch and sparse compilers convert them)
            net_ = Network(name="peers")
            cell = NonSpikingNeuron(
                membrane_capacitance=C_NF, membrane_conductance=G_M, resting_potential=E_R, bias=I_B
            )
            net_.add_population(cell, [n], name="pop", initial_value=nw["V0"].copy())
            net_.add_connection(NonSpikingMatrixConnection(gmax, es, lo, hi), "pop", "pop")
            net_.add_output("pop")
            return net_.compile(dt=DT, backend=backend)

        torch.set_default_dtype(torch.float64)
        t0 = time.perf_counter()
        model = build(net)
        model()
        b = time.perf_counter() - t0
        model.reset()
        for _ in range(CHECK_STEPS):
            out_ = model()
        v = np.asarray(out_.to_dense() if hasattr(out_, "to_dense") else out_, dtype=float).reshape(-1).copy()
        wall, cpu = _timed(lambda: [model() for _ in range(steps)])
        res = {
            "build_s": b,
            "step_s": wall / steps,
            "cpu_step_s": cpu / steps,
            "V": v,
            "version": f"{_dist_version('sns-toolbox')} ({backend}, torch {torch.__version__})",
        }
        if percall:
            m2 = build(make_network(10, 3))
            m2()
            w, _ = _timed(lambda: [m2() for _ in range(2000)])
            res["call_s"] = w / 2000
        return res

    return run


WORKERS = {
    "ours": _ours,
    "scipy.sparse": _scipy,
    "brian2-runtime": _brian_runtime,
    "brian2-standalone": _brian_standalone,
    "snstoolbox-numpy": _snstoolbox("numpy"),
    "snstoolbox-torch": _snstoolbox("torch"),
    "snstoolbox-sparse": _snstoolbox("sparse"),
}
_IMPORTS = {
    "scipy.sparse": "scipy",
    "brian2-runtime": "brian2",
    "brian2-standalone": "brian2",
    "snstoolbox-numpy": "sns_toolbox",
    "snstoolbox-torch": "sns_toolbox",
    "snstoolbox-sparse": "sns_toolbox",
}


def _dist_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "?"


def _timed(fn) -> tuple[float, float]:
    c0, t0 = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def steps_for(n: int) -> int:
    """Timed steps: about 2e8 synapse updates per run, at least 20 and at most 2000."""
    return int(max(20, min(2000, 2e8 / (n * min(FAN_IN, n - 1)))))


def worker(peer: str, n: int, out: str, percall: bool) -> None:
    net = make_network(n)
    res = WORKERS[peer](net, steps_for(n), percall)
    np.save(out + ".npy", res.pop("V"))
    res["steps"] = steps_for(n)
    Path(out + ".json").write_text(json.dumps(res))


# ---------------------------------------------------------------------------- driver
def installed(peer: str, exe: str = sys.executable) -> str | None:
    """'' if the peer's package imports in ``exe``, else the reason."""
    mod = _IMPORTS.get(peer)
    if mod is None:
        return ""
    probe = f"import {mod}" + ("; import torch" if mod == "sns_toolbox" else "")
    r = subprocess.run([exe, "-c", probe], capture_output=True, text=True)
    return "" if r.returncode == 0 else (r.stderr.strip().splitlines() or ["import failed"])[-1][:100]


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def bandwidth_gbs() -> tuple[float, float]:
    """(read, copy) bandwidth of this core in GB/s: numpy sum of a 400 MB array, and a copy of
    it (read + written bytes), best of three."""
    a = np.ones(50_000_000)
    b = np.empty_like(a)
    np.copyto(b, a)
    read = copy = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        a.sum()
        t1 = time.perf_counter()
        np.copyto(b, a)
        t2 = time.perf_counter()
        read, copy = min(read, t1 - t0), min(copy, t2 - t1)
    return a.nbytes / read / 1e9, 2 * a.nbytes / copy / 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="100,1000,10000,100000")
    ap.add_argument("--peers", default=",".join(PEERS))
    ap.add_argument("--json", help="also write the results as JSON")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per peer and size")
    ap.add_argument(
        "--python",
        action="append",
        default=[],
        metavar="MODULE=PYTHON",
        help="interpreter for the peers of one package, e.g. brian2=/opt/brian/bin/python (Brian2 2.9, the "
        "last for Python 3.11, needs numpy < 2.4)",
    )
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--percall", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.worker, args.n, args.out, args.percall)
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    pythons = dict(item.split("=", 1) for item in args.python)
    peers = [p for p in args.peers.split(",") if p]
    print(
        f"peers benchmark, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{_cpu_name()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"{FAN_IN} synapses per neuron, dt = {DT} ms, "
        "1 thread, each peer in its own process"
    )
    results: list[dict[str, Any]] = []
    refs: dict[int, dict[str, np.ndarray]] = {}
    ours_step: dict[int, float] = {}
    head = (
        f"{'peer':>18} {'N':>7} {'synapses':>9} {'build s':>8} {'µs/step':>10} {'CPU µs':>9} {'Gsyn/s':>7} "
        f"{'ratio':>7} {'max|ΔV| mV':>11} {'vs':>5} {'µs/call N=10':>12}  version"
    )
    print(head)
    with tempfile.TemporaryDirectory() as tmp:
        for peer in peers:
            exe = pythons.get(_IMPORTS.get(peer, ""), sys.executable)
            why = installed(peer, exe)
            if why:
                print(f"{peer:>18}  not installed ({why})")
                results.append({"peer": peer, "skipped": why})
                continue
            for j, n in enumerate(sizes):
                if n > MAX_N.get(peer, 10**9):
                    print(f"{peer:>18} {n:>7}  not run (dense N×N matrices: {8 * n * n * 6 / 1e9:.0f} GB)")
                    continue
                out = os.path.join(tmp, f"{peer}-{n}")
                cmd = [exe, __file__, "--worker", peer, "--n", str(n), "--out", out]
                if j == 0:
                    cmd.append("--percall")
                try:
                    r = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
                except subprocess.TimeoutExpired:
                    print(f"{peer:>18} {n:>7}  timed out after {args.timeout:.0f} s")
                    continue
                if r.returncode != 0:
                    msg = (r.stderr.strip().splitlines() or ["?"])[-1][:120]
                    print(f"{peer:>18} {n:>7}  failed: {msg}")
                    results.append({"peer": peer, "n": n, "failed": msg})
                    continue
                res = json.loads(Path(out + ".json").read_text())
                V = np.load(out + ".npy")
                if n not in refs:
                    net = make_network(n)
                    refs[n] = {"fwd": fwd_euler_reference(net, CHECK_STEPS)}
                if peer == "ours":
                    refs[n]["exp"] = V
                    ours_step[n] = res["cpu_step_s"]
                kind = "exp" if peer in EXP_EULER else "fwd"
                ref = refs[n].get(kind)
                diff = (
                    float(np.max(np.abs(V - ref)))
                    if ref is not None and ref.shape == V.shape
                    else float("nan")
                )
                S = n * min(FAN_IN, n - 1)
                ratio = res["cpu_step_s"] / ours_step[n] if n in ours_step else float("nan")
                call = f"{res['call_s'] * 1e6:12.1f}" if "call_s" in res else f"{'':>12}"
                line = (
                    f"{peer:>18} {n:>7} {S:>9} {res['build_s']:8.2f} {res['step_s'] * 1e6:10.1f} "
                    f"{res['cpu_step_s'] * 1e6:9.1f} {S / res['cpu_step_s'] / 1e9:7.3f} {ratio:6.2f}x "
                    f"{diff:11.1e} "
                    f"{kind:>5} {call}  {res['version']}"
                )
                print(line, flush=True)
                results.append(
                    {
                        "peer": peer,
                        "n": n,
                        "synapses": S,
                        **res,
                        "max_dV": diff,
                        "reference": kind,
                        "ratio_to_ours": ratio,
                    }
                )
    bw_read, bw_copy = bandwidth_gbs()
    from sns_compiler import kernel as _kernel

    seg = getattr(_kernel, "SEGMENT_ROW", None)
    per_syn = 12 if seg is not None and FAN_IN > seg else 20  # bytes the kernel streams per synapse
    big = [r for r in results if r.get("peer") == "ours" and r.get("synapses", 0) >= 5e6]
    print(
        f"memory bandwidth of one core: read {bw_read:.1f} GB/s, copy {bw_copy:.1f} GB/s; the kernel streams "
        f"{per_syn} B per synapse at {FAN_IN} synapses a row -> bound {bw_read / per_syn:.2f} Gsyn/s "
        f"(20 B: {bw_read / 20:.2f})"
    )
    for r in big:
        g = r["synapses"] / r["cpu_step_s"] / 1e9
        print(
            f"ours at {r['synapses']:.0e} synapses: {g:.3f} Gsyn/s (CPU time) = "
            f"{100 * g / (bw_read / per_syn):.0f} % of that bound"
        )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(
            json.dumps(
                {"read_GBs": bw_read, "copy_GBs": bw_copy, "bytes_per_synapse": per_syn, "results": results},
                indent=1,
                default=float,
            )
        )


if __name__ == "__main__":
    main()
