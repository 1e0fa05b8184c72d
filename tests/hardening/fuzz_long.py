"""The long fuzz run of issue 11: >= 10,000 mutants per file kind, counts printed per kind.

    nice -n 10 .venv/bin/python tests/hardening/fuzz_long.py [--mutants 10000] [--seed 11] [--only KIND]

Prints, per kind, the number of mutants, how many were refused with an SNSError, accepted (ok),
ended in another exception (tracebacks) or ran past the per-mutant timeout (hangs), then the most
common traceback lines and up to two mutants that caused one. Exit status 1 if any traceback or
hang occurred. See tests/hardening/fuzzlib.py for the kinds and the mutations.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzzlib  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mutants", type=int, default=10_000, help="mutants per kind (default 10000)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per mutant before it is a hang")
    ap.add_argument("--only", action="append", help="run only these kinds")
    ap.add_argument(
        "--extra", action="store_true", help="also the body mapping reader (sns_compiler.body.mapping)"
    )
    args = ap.parse_args()
    ws = fuzzlib.Workspace()
    bad = 0
    try:
        for kind in ws.kinds() + (ws.extra_kinds() if args.extra else []):
            if args.only and kind.name not in args.only:
                continue
            t0 = time.perf_counter()
            tally = fuzzlib.run_kind(
                kind, args.mutants, random.Random(f"{args.seed}-{kind.name}"), args.timeout
            )
            print(
                f"{tally.line(kind.name)}  ({len(kind.seeds)} seed files, {time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
            for line, count in tally.kinds.most_common(10):
                print(f"    {count:5d} x {line}")
            for ex in tally.examples[:2]:
                print("    " + ex[-3000:].replace("\n", "\n    "))
            bad += tally.tracebacks + tally.hangs
    finally:
        ws.close()
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
