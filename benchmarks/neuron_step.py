"""Cost of one neural step on the walking-sized network (1,098 neurons, 1,350 synapses, 60 NaP),
the kernel against the one it replaced (benchmarks/kernel_baseline.py), in one process.

Both run the same state from the same inputs, 5 steps per call as the closed loop calls them
(0.5 ms physics step, 0.1 ms neural step) and 1,000 steps per call; interleaved repeats, best
CPU time of each; and the kernel with its parameters trusted (``Simulator.trust_arrays``, as
``run_closed_loop`` runs it: the network's arrays compared once, not at every call).

These inputs are constant, so most neurons settle and the event-driven steps skip them. In a
closed loop the sensors change at every physics step and about a third of the neurons move at
each step, so the last case replays the external currents of a closed loop: the network driven
by SimRoach2's body on MuJoCo (benchmarks/body.py's loop, feet stuck) for ``REPLAY_MS``, its
``I_ext`` taken before each physics step, then given again to each kernel, 5 steps a call.
Prints µs per step and the ratios. Run: ``python benchmarks/neuron_step.py``.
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

#: ms of closed loop whose external currents the last case replays
REPLAY_MS = 1500.0


def closed_loop_currents(net, duration_ms: float = REPLAY_MS) -> np.ndarray:
    """``I_ext`` (nA) of ``net`` before each 0.5 ms physics step of a closed loop with SimRoach2
    on the mapping's defaults (rows: physics steps)."""
    import body

    from sns_compiler.body.mapping import load_mapping

    mp = load_mapping(body.MAPPING)
    loop = body._make_loop(mp, net, False, False)
    out = np.zeros((int(round(duration_ms / mp.dt_physics_ms)), net.n_neurons))
    for k in range(out.shape[0]):
        out[k] = loop.sim.I_ext
        loop.step()
    loop.world.close()
    return out


def replay(currents: np.ndarray, fn, sim) -> float:
    """CPU µs per neural step of ``fn(5)`` over the rows of ``currents`` written into
    ``sim.I_ext`` (the copy not timed)."""
    t = 0.0
    I = sim.I_ext
    for row in currents:
        I[:] = row
        t0 = time.process_time()
        fn(5)
        t += time.process_time() - t0
    return t / (5 * currents.shape[0]) * 1e6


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
    # the closed loop's currents: every kernel from the same fresh state at each repeat
    currents = closed_loop_currents(net)
    best = {"baseline": np.inf, "kernel": np.inf, "trusted": np.inf}
    finals = {}
    for _ in range(max(1, repeats // 2)):
        for name in best:
            s = sns.Simulator(net, dt=0.1)
            if name == "trusted":
                s.trust_arrays(True)
            if name == "baseline":
                Vb, hb = s.V.copy(), s.h.copy()

                def fn(n: int, Vb=Vb, hb=hb, s=s) -> None:
                    baseline_run_steps(n, 0.1, Vb, hb, net.nrn, s.I_ext, net.cls_pre, net.cls_par,
                                       net.indptr, net.syn_cls, net.syn_w, net.nap_idx, nap_par, ch[:n], p1,
                                       e, e, 1, rec, 0, w)
                w[:] = 0.0
                w[0] = np.nan
                finals[name] = Vb
            else:
                fn = s.advance
                finals[name] = s.V
            best[name] = min(best[name], replay(currents, fn, s))
    same = np.abs(finals["kernel"] - finals["baseline"]).max()
    print(f"  closed-loop currents ({REPLAY_MS:g} ms of SimRoach2 on MuJoCo, 5 steps/call): baseline "
          f"{best['baseline']:.2f} µs/step, kernel {best['kernel']:.2f} µs/step (ratio "
          f"{best['kernel'] / best['baseline']:.2f}), trusted {best['trusted']:.2f} µs/step (ratio "
          f"{best['trusted'] / best['baseline']:.2f}); final V: kernel vs baseline max |ΔV| {same:.1e} mV, "
          f"trusted == kernel: {np.array_equal(finals['trusted'], finals['kernel'])}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
