"""Benchmark: the SimRoach2 closed loop, old settings against the defaults, section by section.

    .venv/bin/python benchmarks/body.py [--seconds 1.0] [--repeat 3]

Settings (all in this one process, same machine state):
  old       PyBullet, physics 0.1 ms, neural 0.05 ms, 50 solver iterations, stuck feet keep their
            ground contact, and the neural kernel before the single-pass rewrite
            (benchmarks/kernel_baseline.py): the loop as it stood before the 0.5 ms defaults;
  pybullet  PyBullet at its 0.5 ms settings (two 0.25 ms engine substeps, 30 iterations, stuck
            feet without contact, the current kernel): the defaults until MuJoCo became the body's
            engine;
  default   the mapping's settings (bodies/simroach2/simroach2.yaml: MuJoCo, physics 0.5 ms,
            neural 0.1 ms, MuJoCo's implicit joint damping), the current kernel.
Cases: the body alone (muscles at rest voltage), the 996-neuron benchmark network
(bodies/simroach2/bench) and the walking-sized synthetic network (benchmarks/networks:
1,098 neurons, 1,350 synapses, 60 NaP), feet stuck, recording every 1 ms as ``sns run`` does.

Per physics step, thread CPU time (µs) of: engine (the engine's step), glue (sensing,
motor-neuron gather, foot rule, fused torques, sending torques), neural (the network's steps)
and recording; then the real-time factor as CPU time and as wall time. Best of ``--repeat`` runs
by CPU time (the machine is shared: wall time varies with load, CPU time much less). Then the
engines alone, interleaved: PyBullet at its 0.5 ms settings against MuJoCo at the mapping's.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from sns_compiler.body.closed_loop import BodyRecorder, ClosedLoop  # noqa: E402
from sns_compiler.body.mapping import load_mapping  # noqa: E402

MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
NETWORKS = {
    "996-neuron bench network": ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml",
    "walking-sized network": ROOT / "benchmarks" / "networks" / "walking_size.yaml",
}
SECTIONS = ("engine", "glue", "neural", "recording")


def pybullet_settings(mp):
    """The mapping on PyBullet at its 0.5 ms settings: two 0.25 ms engine substeps (with one,
    stance legs lose their propulsion; docs/closed-loop.md, "Fidelity")."""
    return mp.on_engine("pybullet")


def old_settings(mp):
    """The mapping with the settings of the loop before the 0.5 ms defaults (PyBullet)."""
    return dataclasses.replace(mp, engine="pybullet", engine_substeps=1, dt_physics_ms=0.1, dt_neural=0.05,
                               substeps=2, solver_iterations=50)


class _BaselineSim:
    """A Simulator whose advance() runs the previous kernel (same arrays, same state)."""

    def __init__(self, sim):
        from kernel_baseline import baseline_run_steps

        self.sim, self.k = sim, baseline_run_steps
        self.net, self.dt, self.I_ext = sim.net, sim.dt, sim.I_ext
        self._e = np.zeros(0, dtype=np.int64)
        self._p = np.zeros(1, dtype=np.int64)
        self._ch = np.zeros((64, 0))
        self._rec = np.zeros((0, 0))
        self._work = np.zeros((6, max(sim.net.n_neurons, sim.net.cls_pre.shape[0], 1)))  # its own scratch
        self._work[0] = np.nan

    @property
    def V(self):
        return self.sim.V

    def set_stimuli(self, stimuli):
        pass

    def advance(self, n):
        s, net = self.sim, self.net
        self.k(n, s.dt, s._V, s.h, net.nrn, s.I_ext, net.cls_pre, net.cls_par, net.indptr, net.syn_cls,
               net.syn_w, net.nap_idx, net.nap_par, self._ch[:n], self._p, self._e, self._e, 1, self._rec,
               0, self._work)
        s.t += n * s.dt


def _make_loop(mp, net, stuck_contact, baseline, extra=None):
    import sns_compiler as sns

    sim = sns.Simulator(net, dt=mp.dt_neural)
    if baseline:
        sim = _BaselineSim(sim)
    orig = mp.world_settings

    def settings(fixed_base=False, base_height=None):
        return dataclasses.replace(orig(fixed_base, base_height), stuck_contact=stuck_contact,
                                   **(extra or {}))

    mp.world_settings = settings  # type: ignore[method-assign]
    try:
        loop = ClosedLoop(mp, sim)
    finally:
        del mp.world_settings
    for f in loop.world.foot_names:
        loop.world.stick(f)
    return loop


def run_case(mp, net, n, stuck_contact=False, baseline=False, extra=None):
    """(µs per physics step of each section, CPU real-time factor, wall real-time factor);
    ``extra``: further world settings (the MuJoCo engine's)."""
    every = max(1, int(round(1.0 / mp.dt_physics_ms)))
    if net is None:
        loop = _body_only(mp, stuck_contact, extra)
    else:
        loop = _make_loop(mp, net, stuck_contact, baseline, extra)
    rec = BodyRecorder(loop, n // every + 2)
    loop.step()  # compile
    acc = np.zeros(3)
    t_rec = 0.0
    c0, w0 = time.thread_time(), time.perf_counter()
    for k in range(1, n + 1):
        loop.step_profiled(acc)
        if k % every == 0:
            t = time.thread_time()
            rec.record()
            t_rec += time.thread_time() - t
    cpu, wall = time.thread_time() - c0, time.perf_counter() - w0
    loop.world.close()
    per = dict(zip(("glue", "neural", "engine"), acc / n * 1e6, strict=True))
    per["recording"] = t_rec / n * 1e6
    sim_s = n * mp.dt_physics_ms * 1e-3
    return per, sim_s / cpu, sim_s / wall


class _NoNet:
    """A network of the mapping's neuron names, all at rest: the body alone."""

    def __init__(self, mp):
        names = sorted({m.motor_neuron for m in mp.muscles if m.motor_neuron}
                       | {s.neuron for s in mp.sensors} | {f.neuron for f in mp.feet if f.neuron})
        self.names = names
        self._i = {n: i for i, n in enumerate(names)}
        self.meta = {}

    def neuron_index(self, name):
        return self._i[name]


class _NoSim:
    def __init__(self, mp):
        self.net = _NoNet(mp)
        self.dt = mp.dt_neural
        self.I_ext = np.zeros(len(self.net.names))
        self.V = np.full(len(self.net.names), mp.motor_rest)
        # stance neurons high: the feet stay stuck
        for f in mp.feet:
            if f.neuron:
                self.V[self.net.neuron_index(f.neuron)] = f.stick_above + 5.0

    def advance(self, n):
        pass


def _body_only(mp, stuck_contact, extra=None):
    orig = mp.world_settings

    def settings(fixed_base=False, base_height=None):
        return dataclasses.replace(orig(fixed_base, base_height), stuck_contact=stuck_contact,
                                   **(extra or {}))

    mp.world_settings = settings  # type: ignore[method-assign]
    try:
        loop = ClosedLoop(mp, _NoSim(mp))
    finally:
        del mp.world_settings
    for f in loop.world.foot_names:
        loop.world.stick(f)
    return loop


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    import sns_compiler as sns

    mp_new = load_mapping(MAPPING)
    mp_pb = pybullet_settings(mp_new)
    mp_old = old_settings(mp_new)
    nets = {"body alone": None} | {k: sns.compile_file(v) for k, v in NETWORKS.items()}
    print(f"SimRoach2: {len(mp_new.joints)} joints, {len(mp_new.muscles)} muscles, 6 feet stuck; "
          f"{args.seconds:g} s simulated per run, best of {args.repeat} by CPU time")
    for label, mp, what in (("old", mp_old, "stuck feet in contact, previous kernel"),
                            ("pybullet", mp_pb, "stuck feet without contact"),
                            ("default", mp_new, "the mapping's settings")):
        print(f"  {label + ':':9s} {mp.engine}, physics {mp.dt_physics_ms:g} ms ({mp.engine_substeps} engine "
              f"substep{'s' if mp.engine_substeps > 1 else ''}), neural {mp.dt_neural:g} ms, "
              f"{mp.solver_iterations} iterations, {what}")
    head = (f"{'case':28s} {'settings':8s} " + " ".join(f"{s:>9s}" for s in SECTIONS)
            + f" {'µs/step':>8s} {'s/sim s':>8s} {'RTF cpu':>8s} {'RTF wall':>8s}")
    print("\nper physics step, µs of thread CPU time\n" + head)
    for name, net in nets.items():
        res = {}
        for label, mp, kw in (("old", mp_old, {"stuck_contact": True, "baseline": True}),
                              ("pybullet", mp_pb, {}), ("default", mp_new, {})):
            n = int(round(args.seconds * 1e3 / mp.dt_physics_ms))
            runs = [run_case(mp, net, n, **kw) for _ in range(args.repeat)]
            per, rtf_cpu, rtf_wall = max(runs, key=lambda r: r[1])
            res[label] = rtf_cpu
            tot = sum(per.values())
            print(f"{name:28s} {label:8s} " + " ".join(f"{per[s]:9.1f}" for s in SECTIONS)
                  + f" {tot:8.1f} {1 / rtf_cpu:8.3f} {rtf_cpu:8.2f} {rtf_wall:8.2f}")
        r_old, r_pb = res["default"] / res["old"], res["default"] / res["pybullet"]
        print(f"{'':28s} {'ratio':8s} real-time factor (CPU): default/old {r_old:.1f}x, "
              f"default/pybullet {r_pb:.2f}x")
    pb_us, mj_us, ratio = engine_step_costs(mp_pb, mp_new)
    print(f"\nengine alone, interleaved (20 blocks of 200 steps, median µs of thread CPU per "
          f"{mp_new.dt_physics_ms:g} ms step): PyBullet {pb_us:.1f} ({mp_pb.engine_substeps} substeps, "
          f"{mp_pb.solver_iterations} iterations), MuJoCo {mj_us:.1f}; PyBullet/MuJoCo {ratio:.1f}x")
    return 0


def engine_step_costs(mp_pb, mp_mj, blocks=20, steps=200):
    """Per physics step thread CPU time (µs) of the engine alone, PyBullet against MuJoCo,
    interleaved in blocks of ``steps`` steps (feet stuck, muscles at rest): (PyBullet median,
    MuJoCo median, the per-block ratios' median)."""
    bodies = []
    for m in (mp_pb, mp_mj):
        body = m.build_body()
        for f in body.world.foot_names:
            body.world.stick(f)
        V = np.full(len(m.muscles), m.motor_rest)
        for _ in range(200):  # settle
            body.step(V)
        bodies.append((body, V))
    per = [[], []]
    for _ in range(blocks):
        for i, (body, V) in enumerate(bodies):
            w = body.world
            t_eng = 0.0
            for _ in range(steps):
                body.compute_torques(V)
                w.apply_torques(body.tau)
                t0 = time.thread_time()
                w.step()
                t_eng += time.thread_time() - t0
            per[i].append(t_eng / steps * 1e6)
    for body, _ in bodies:
        body.world.close()
    pb_us, mj_us = np.array(per[0]), np.array(per[1])
    return float(np.median(pb_us)), float(np.median(mj_us)), float(np.median(pb_us / mj_us))


if __name__ == "__main__":
    sys.exit(main())
