"""One SHA-256 per network over its compiled arrays, names, metadata and a short simulation.

Run: ``.venv/bin/python tools/output_snapshot.py [--timing]`` from the project root. Covers every
network under ``networks/examples``, every library template of ``networks/lib`` wrapped as the
test harness wraps it (``sns_compiler.testing.wrapper_yaml``: an instance ``dut`` with one input
channel per in/inout port), ``networks/simroach2/simroach2.yaml`` and the benchmark network
``benchmarks/networks/walking_size.yaml`` (generated if missing). Each network is compiled and run
for 200 steps with its own stimuli (the wrapped templates: a 10 nA step at 5 ms into every input).

The digest covers a *fixed* set of arrays and metadata keys (those of format 2), so that arrays a
later version adds do not change it: diff two outputs to show that a refactoring keeps every
result bit-identical. ``--timing`` also prints the CPU time of elaborating simroach2 (best of 5).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STEPS = 200
#: the arrays of a format-2 CompiledNetwork (nap_par: its first 9 rows)
ARRAYS = (
    "nrn", "E_r", "V0", "R", "cls_pre", "cls_par", "indptr", "syn_cls", "syn_w", "syn_pre",
    "nap_idx", "nap_par", "ch_ptr", "ch_idx", "ch_scale",
)  # fmt: skip
META = ("sources", "params", "record", "stimuli", "dt", "duration", "instances", "syn_type_names", "compact")


def _digest(net, V: np.ndarray) -> str:
    h = hashlib.sha256()
    for k in ARRAYS:
        a = np.ascontiguousarray(getattr(net, k))
        if k == "nap_par":
            a = np.ascontiguousarray(a[:9])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    h.update(json.dumps(net.names).encode())
    h.update(json.dumps(net.input_names).encode())
    meta = {k: net.meta.get(k) for k in META}
    h.update(json.dumps(meta, sort_keys=True, default=str).encode())
    V = np.ascontiguousarray(V)
    h.update(f"V|{V.shape}|".encode())
    h.update(V.tobytes())
    return h.hexdigest()


def _run(net, stimuli: list | None) -> np.ndarray:
    from sns_compiler import Simulator

    sim = Simulator(net, net.dt or 0.1)
    rec = sim.run(STEPS * sim.dt, record=["*"], stimuli=stimuli)
    return rec.V


def _one(label: str, path: Path, lib_stimuli: bool = False) -> str:
    from sns_compiler import compile_graph
    from sns_compiler.elaborate import elaborate
    from sns_compiler.errors import SNSError

    try:
        net = compile_graph(elaborate(path))
    except SNSError as exc:
        first = str(exc).splitlines()[0] if str(exc) else ""
        return f"{label}  error  {hashlib.sha256(str(exc).encode()).hexdigest()[:16]}  {first[:90]}"
    stimuli = None
    if lib_stimuli:
        stimuli = [{"input": c, "kind": "step", "value": 10.0, "start": 5.0} for c in net.input_names] or None
    V = _run(net, stimuli if lib_stimuli else None)
    return f"{label}  {_digest(net, V)}  N={net.n_neurons} S={net.n_synapses} nap={len(net.nap_idx)}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timing", action="store_true", help="also time elaborating simroach2")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from sns_compiler.library_cli import catalogue
    from sns_compiler.testing import wrapper_yaml

    walking = ROOT / "benchmarks" / "networks" / "walking_size.yaml"
    if not walking.exists():
        subprocess.run([sys.executable, str(walking.parent / "make_walking_size.py")], check=True)
    lines = []
    for p in sorted((ROOT / "networks" / "examples").glob("*.yaml")):
        lines.append(_one(f"examples/{p.name}", p))
    # a fixed directory: the wrapper's path is part of the metadata (sources, instance locations)
    tmp = Path(tempfile.gettempdir()) / "sns_output_snapshot"
    tmp.mkdir(exist_ok=True)
    for name, (path, _tpl) in catalogue(ROOT / "networks" / "lib").items():
        wrap = tmp / f"{name}.yaml"
        wrap.write_text(wrapper_yaml(path, name))
        lines.append(_one(f"lib/{path.name}:{name}", wrap, lib_stimuli=True))
    lines.append(_one("simroach2/simroach2.yaml", ROOT / "networks" / "simroach2" / "simroach2.yaml"))
    lines.append(_one("benchmarks/walking_size.yaml", walking))
    print("\n".join(lines))
    if args.timing:
        from sns_compiler.elaborate import elaborate

        target = ROOT / "networks" / "simroach2" / "simroach2.yaml"
        elaborate(target)
        best = []
        for _ in range(5):
            t0 = time.process_time()
            g = elaborate(target)
            best.append(time.process_time() - t0)
        print(f"timing: elaborate simroach2 ({g.n_neurons} neurons, {g.n_synapses} synapses): "
              f"best {min(best):.3f} s CPU, median {sorted(best)[2]:.3f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
