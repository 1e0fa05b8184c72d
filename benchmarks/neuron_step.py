"""Cost of one neural step on the walking-sized network (1,098 neurons, 1,350 synapses, 60 NaP),
the kernel against the one it replaced (benchmarks/kernel_baseline.py), in one process.

Both run the same state from the same inputs, 5 steps per call as the closed loop calls them
(0.5 ms physics step, 0.1 ms neural step) and 1,000 steps per call; interleaved repeats, best
CPU time of each; and the kernel with its parameters trusted (``Simulator.trust_arrays``, as
``run_closed_loop`` runs it: the network's arrays compared once, not at every call). Prints µs
per step and the ratios. Run: ``python benchmarks/neuron_step.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from kernel_baseline import baseline_run_steps  # noqa: E402

import sns_compiler as sns  # noqa: E402


def main(network: str = "benchmarks/networks/walking_size.yaml", repeats: int = 7) -> None:
    net = sns.compile_file(ROOT / network)
    rng = np.random.default_rng(1)
    I = rng.uniform(0, 6, net.n_neurons) * (rng.random(net.n_neurons) < 0.3)
    sim = sns.Simulator(net, dt=0.1)
    sim.I_ext[:] = I
    sim.advance(10_000)  # a settled state, shared by the kernels
    trusted = sns.Simulator(net, dt=0.1)
    trusted.set_state(sim.V, sim.h, sim.m)
    trusted.I_ext[:] = I
    trusted.trust_arrays(True)
    V, h = sim.V.copy(), sim.h.copy()
    w = np.zeros((6, max(net.n_neurons, net.cls_pre.shape[0], 1)))
    w[0] = np.nan
    e = np.zeros(0, dtype=np.int64)
    p1 = np.zeros(1, dtype=np.int64)
    ch = np.zeros((1000, 0))
    rec = np.zeros((0, 0))
    nap_par = np.ascontiguousarray(net.nap_par[:9])

    def old(n: int) -> None:
        baseline_run_steps(n, 0.1, V, h, net.nrn, I, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
                           net.syn_w, net.nap_idx, nap_par, ch[:n], p1, e, e, 1, rec, 0, w)

    def new(n: int) -> None:
        sim.advance(n)

    def new_trusted(n: int) -> None:
        trusted.advance(n)

    old(10), new(10), new_trusted(10)
    print(f"{network}: {net.n_neurons} neurons, {net.n_synapses} synapses, {len(net.nap_idx)} NaP")
    for per, calls in ((5, 4000), (1000, 20)):
        best = {"baseline": np.inf, "kernel": np.inf, "trusted": np.inf}
        for _ in range(repeats):
            for name, fn in (("baseline", old), ("kernel", new), ("trusted", new_trusted)):
                t0 = time.process_time()
                for _ in range(calls):
                    fn(per)
                best[name] = min(best[name], (time.process_time() - t0) / (calls * per) * 1e6)
        print(f"  {per:5d} steps/call: baseline {best['baseline']:.2f} µs/step, kernel {best['kernel']:.2f} "
              f"µs/step (ratio {best['kernel'] / best['baseline']:.2f}), trusted {best['trusted']:.2f} "
              f"µs/step (ratio {best['trusted'] / best['baseline']:.2f})")


if __name__ == "__main__":
    main(*sys.argv[1:2])
