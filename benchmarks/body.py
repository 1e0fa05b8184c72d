"""Benchmark: physics steps per second and real-time factor of the SimRoach2 body.

    .venv/bin/python benchmarks/body.py [--seconds 1.0] [--repeat 3]

Cases (all at the mapping's dt, 0.1 ms, feet stuck, muscles at rest activation), each for
the solver iteration counts given (default 50, the mapping's value, and 20):
  body       full body: 60 muscles, 30 passive elements, implicit damper, sticky feet;
  network    body + the ~1000-neuron benchmark network (bodies/simroach2/bench), sensors and
             foot rule, through ClosedLoop (2 neural steps of 0.05 ms per physics step).
Prints the best of ``--repeat`` runs (this machine is shared; medians are noisier).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sns_compiler.body.closed_loop import ClosedLoop  # noqa: E402
from sns_compiler.body.mapping import load_mapping  # noqa: E402

MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
NETWORK = ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml"


def _stuck_body(mp):
    body = mp.build_body()
    for f in body.world.foot_names:
        body.world.stick(f)
    return body


def bench_body(mp, n):
    """Returns (steps/s, fraction of the time spent in stepSimulation)."""
    body = _stuck_body(mp)
    w = body.world
    V = np.full(len(body.muscles), mp.motor_rest)
    body.step(V)  # compile
    t_phys = 0.0
    t0 = time.perf_counter()
    for _ in range(n):
        body.compute_torques(V)
        w.apply_torques(body.tau)
        t1 = time.perf_counter()
        w.step()  # stepSimulation (and invalidates the joint-state cache)
        t_phys += time.perf_counter() - t1
    dt = time.perf_counter() - t0
    w.close()
    return n / dt, t_phys / dt


def bench_network(mp, net, n):
    import sns_compiler as sns

    sim = sns.Simulator(net, dt=mp.dt_neural)
    loop = ClosedLoop(mp, sim)
    for f in loop.world.foot_names:
        loop.world.stick(f)
    loop.step()
    t0 = time.perf_counter()
    for _ in range(n):
        loop.step()
    dt = time.perf_counter() - t0
    loop.world.close()
    return n / dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--iterations", type=int, nargs="*", default=[50, 20],
                    help="solver iterations to compare (the mapping's default is 50)")
    args = ap.parse_args(argv)
    import sns_compiler as sns

    mp = load_mapping(MAPPING)
    net = sns.compile_file(NETWORK)
    n = int(round(args.seconds / mp.dt_physics))
    print(f"SimRoach2 body: {len(mp.joints)} joints, {len(mp.muscles)} muscles, 6 sticky feet; "
          f"dt = {mp.dt_physics * 1e3:g} ms; network {net.n_neurons} neurons, "
          f"{net.n_synapses} synapses, {mp.substeps} neural steps per physics step; "
          f"{n} steps per run, best of {args.repeat}")
    for iters in args.iterations:
        mp.solver_iterations = iters
        print(f" solver iterations {iters}:")
        runs = [bench_body(mp, n) for _ in range(args.repeat)]
        best, share = max(runs)
        print(f"  {'body (muscles + sticky feet)':32s} {best:8.0f} steps/s   real-time factor "
              f"{best * mp.dt_physics:.3f}   (median {np.median([r for r, _ in runs]):.0f}; "
              f"stepSimulation {share * 100:.0f} % of the time)")
        rates = [bench_network(mp, net, n) for _ in range(args.repeat)]
        best = max(rates)
        print(f"  {'body + ~1000-neuron network':32s} {best:8.0f} steps/s   real-time factor "
              f"{best * mp.dt_physics:.3f}   (median {np.median(rates):.0f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
