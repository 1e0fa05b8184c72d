"""CPU time of elaborating a walking-sized network again, and of the value-only change path.

Run: ``.venv/bin/python tools/elaboration_timing.py [NETWORK.yaml] [--repeat 7]`` (default:
``networks/simroach2/simroach2.yaml``, 849 neurons). Prints the best and median CPU time of
``elaborate`` (files read and parsed again each time; expressions parsed once per process) and
of ``compile_file``, and of ``sns_compiler.provenance.apply_values`` for a root parameter and an
instance parameter change (each result checked bit-identical to a full compile first).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cpu(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    fn()  # warm (numba, parse cache)
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    times.sort()
    return times[0], times[len(times) // 2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network", nargs="?", default=str(ROOT / "networks" / "simroach2" / "simroach2.yaml"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--root", default="pi_C=3 nF", help="a root parameter change NAME=VALUE")
    ap.add_argument("--instance", default="leg_L1.phase.cpg.delta=-0.5 mV", help="inst.path.NAME=VALUE")
    args = ap.parse_args()
    from sns_compiler import compile_file
    from sns_compiler.compiler import _ARRAYS
    from sns_compiler.elaborate import elaborate
    from sns_compiler.provenance import apply_values

    net = compile_file(args.network)
    print(f"{args.network}: {net.n_neurons} neurons, {net.n_synapses} synapses")
    b, m = _cpu(lambda: elaborate(args.network), args.repeat)
    print(f"elaborate again:      best {b:.3f} s, median {m:.3f} s CPU")
    b, m = _cpu(lambda: compile_file(args.network), args.repeat)
    print(f"compile_file again:   best {b:.3f} s, median {m:.3f} s CPU")
    for label, text in (("root", args.root), ("instance", args.instance)):
        name, value = text.split("=", 1)
        change = {name: value}
        got = apply_values(net, change)
        full = compile_file(args.network, change)
        same = all(getattr(got, k).tobytes() == getattr(full, k).tobytes() for k in _ARRAYS)
        b, m = _cpu(lambda change=change: apply_values(net, change), args.repeat)
        print(
            f"apply_values {label:8s} ({text}): path '{got.provenance.how}', bit-identical {same}; "
            f"best {b:.3f} s, median {m:.3f} s CPU"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
