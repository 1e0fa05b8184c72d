"""Bit-identity and compile-time check of the body and rig kernels.

    .venv/bin/python tools/bundle_check.py hash [--out FILE] [--against FILE]
    .venv/bin/python tools/bundle_check.py compile

``hash`` runs, in one process:

* ``gait``: the scripted tripod gait (sns_compiler.body.scripted_gait, 6 Hz, as in
  tests/body/test_fidelity.py) in closed loop for 0.5 s on SimRoach2 at the mapping's settings;
  one SHA-256 per recorded array;
* ``body``: the musculoskeletal body alone (fixed base) for 400 physics steps with a fixed
  pattern of motor-neuron voltages; hash of joint angles, speeds, torques, tensions and
  activations after every step;
* ``rig``: one evaluation of the 1-DOF PI tuning rig (sns_compiler.design.rig.Rig1DOF) of
  joint L1_FTi at its start gains; hash of (θ, V_ext, V_flx);
* ``body_rig``: one evaluation of the body leg rig of the same joint.

It prints one line per item and a combined hash; ``--out`` writes them (JSON), ``--against``
compares with a file written before (items present in both; exit 1 on a difference).

``compile`` measures, in fresh subprocesses with an empty NUMBA_CACHE_DIR, the time of the
first call of each body/rig kernel (compilation) and of the second call, then the same with the
cache just written (the load time of a cached kernel). Seconds of process CPU time (the machine
may be shared: wall time varies with its load, CPU time much less).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
GEN = ROOT / "bodies" / "simroach2" / "generated" / "params.yaml"
JOINT = "L1_FTi"


def _h(*arrays) -> str:
    d = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        d.update(str(a.dtype).encode() + str(a.shape).encode())
        d.update(a.tobytes())
    return d.hexdigest()[:16]


def gait_hashes() -> dict[str, str]:
    import sns_compiler as sns
    from sns_compiler.body.closed_loop import run_closed_loop
    from sns_compiler.body.mapping import load_mapping
    from sns_compiler.body.scripted_gait import tripod_network

    mp = load_mapping(MAPPING)
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "tripod.yaml"
        f.write_text(tripod_network(mp, 6.0, amplitude=0.2, lift=0.35, duration_ms=500.0))
        res = run_closed_loop(sns.compile_file(f), mp, 500.0, stick_at_start=True, progress=False)
    out = {f"gait.{k}": _h(v) for k, v in sorted(res.data.items())}
    out["gait.failure"] = str(res.failure)
    out["gait.steps"] = str(res.steps)
    return out


def body_hash() -> dict[str, str]:
    from sns_compiler.body.mapping import load_mapping

    mp = load_mapping(MAPPING)
    body = mp.build_body(fixed_base=True, base_height=3.0)
    nm = len(mp.muscles)
    phase = np.arange(nm) * 0.37
    rows = []
    try:
        for k in range(400):
            V = mp.motor_rest + 25.0 * (1.0 + np.sin(0.05 * k + phase))
            body.step(V)
            w = body.world
            rows += [w.q.copy(), w.qd.copy(), body.tau.copy(), body.muscles.tension.copy(),
                     body.muscles.activation.copy(), body.passive.tension.copy()]
    finally:
        body.world.close()
    return {"body": _h(*rows)}


def _spec():
    from sns_compiler.design.specs import joint_specs
    from sns_compiler.design.stages import load_body

    return joint_specs(load_body(MAPPING), GEN, [JOINT])[JOINT]


def rig_hash() -> dict[str, str]:
    from sns_compiler.design.rig import Rig1DOF

    spec = _spec()
    rig = Rig1DOF(spec)
    t, q, vp, vn = rig.run(0.3, 1.5, *spec.T_max0[::-1])
    m = rig.metrics(q)
    cost = np.array([[x.rise, x.overshoot, x.settling] for x in m])
    return {"rig": _h(t, q, vp, vn), "rig.metrics": _h(cost)}


def body_rig_hash() -> dict[str, str]:
    from sns_compiler.body.mapping import load_mapping
    from sns_compiler.design.body_rig import run_body_rig
    from sns_compiler.design.stages import rest_angles

    spec = _spec()
    mp = load_mapping(MAPPING)
    t, th, ve, vf = run_body_rig(mp, spec, rest_angles(GEN), 0.3, 1.5, *spec.T_max0[::-1])
    return {"body_rig": _h(t, th, ve, vf, run_body_rig.last_peak)}


def do_hash(args) -> int:
    items: dict[str, str] = {}
    for fn in (gait_hashes, body_hash, rig_hash, body_rig_hash):
        items.update(fn())
    items["combined"] = hashlib.sha256(json.dumps(items, sort_keys=True).encode()).hexdigest()[:16]
    for k, v in items.items():
        print(f"{k:24s} {v}")
    if args.out:
        Path(args.out).write_text(json.dumps(items, indent=1, sort_keys=True) + "\n")
    if args.against:
        ref = json.loads(Path(args.against).read_text())
        common = [k for k in ref if k in items and k != "combined"]
        bad = [k for k in common if ref[k] != items[k]]
        only = sorted(set(ref) ^ set(items))
        print(f"\ncompared {len(common)} items with {args.against}: "
              f"{'all identical' if not bad else 'DIFFERENT: ' + ', '.join(bad)}")
        if only:
            print(f"  present in one run only: {', '.join(only)}")
        return 1 if bad else 0
    return 0


_PROBE = r"""
import sys, time, json
import numpy as np
t0 = time.process_time()
from sns_compiler.body import muscles as mu
from sns_compiler.design import rig as rg
t_import = time.process_time() - t0
sys.path.insert(0, sys.argv[1])
from bundle_check import MAPPING, _spec
from sns_compiler.body.mapping import load_mapping
out = {"import": t_import}

mp = load_mapping(MAPPING)
body = mp.build_body(fixed_base=True, base_height=3.0)
V = np.full(len(mp.muscles), mp.motor_rest)
t = time.process_time(); body.compute_torques(V); out["body_torques first"] = time.process_time() - t
t = time.process_time(); body.compute_torques(V); out["body_torques second"] = time.process_time() - t
ms = body.muscles
t = time.process_time(); ms.step(body.world.q, body.world.qd, V, 5e-4, body.tau)
out["muscle_step first"] = time.process_time() - t
body.world.close()

spec = _spec()
rig = rg.Rig1DOF(spec)
rig.pi.sim.advance(1)  # the network kernel compiled (or loaded) first: the rest is the loop's
t = time.process_time(); rig.run(0.3, 1.5, *spec.T_max0[::-1]); out["rig first"] = time.process_time() - t
t = time.process_time(); rig.run(0.3, 1.5, *spec.T_max0[::-1]); out["rig second"] = time.process_time() - t
print(json.dumps(out))
"""


def do_compile(args) -> int:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        res = {}
        for label in ("fresh cache", "warm cache"):
            p = subprocess.run([sys.executable, "-c", _PROBE, str(Path(__file__).parent)], env=env,
                               capture_output=True, text=True, cwd=ROOT)
            if p.returncode != 0:
                print(p.stderr, file=sys.stderr)
                return 1
            res[label] = json.loads(p.stdout.strip().splitlines()[-1])
    keys = list(res["fresh cache"])
    print(f"{'':22s} {'fresh cache':>12s} {'warm cache':>12s}   (s, process CPU)")
    for k in keys:
        print(f"{k:22s} {res['fresh cache'][k]:12.3f} {res['warm cache'][k]:12.3f}")
    rig_c = res["fresh cache"]["rig first"] - res["fresh cache"]["rig second"]
    bt_c = res["fresh cache"]["body_torques first"] - res["fresh cache"]["body_torques second"]
    print(f"compile of body_torques (first - second call, fresh cache): {bt_c:.3f} s")
    print(f"compile of the rig's loop (first - second call, fresh cache): {rig_c:.3f} s")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    h = sub.add_parser("hash")
    h.add_argument("--out")
    h.add_argument("--against")
    sub.add_parser("compile")
    args = ap.parse_args(argv)
    return do_hash(args) if args.cmd == "hash" else do_compile(args)


if __name__ == "__main__":
    sys.exit(main())
