"""Mutation fuzzing of every reader of YAML input (issue 11): only SNSError may escape.

Shared by the bounded suite test (tests/test_hardening_fuzz.py) and the long run
(tests/hardening/fuzz_long.py). A *kind* is a set of seed files and the reader that consumes them:

* ``network``: every YAML under ``networks/`` — elaborate (with its imports), compile, and run 20
  steps; the file is mutated inside a copy of the ``networks/`` tree so that imports still resolve;
* ``posture``, ``passive``, ``tuning``: the design tools' generated files
  (``bodies/simroach2/generated/``) read by the design stages (rest angles, passive values, tuned
  T_max, the report's table);
* ``mapping_head``, ``design``: what the design tools read of the body mapping and ``design.yaml``.

Mutations are textual (delete, duplicate or swap lines; insert YAML punctuation, control and
non-ASCII characters; replace numbers by extreme ones; truncate) and structural (parse, replace a
value by an odd one, drop or rename a key, dump). Every mutant runs under an alarm; one that takes
longer than ``timeout`` seconds counts as a hang. Network sizes are capped through the SNS_MAX_*
variables so that a mutant asking for 10^7 neurons is refused rather than built.
"""

from __future__ import annotations

import copy
import os
import random
import re
import shutil
import signal
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
GEN = ROOT / "bodies" / "simroach2" / "generated"

CAPS = {
    "SNS_MAX_NEURONS": "20000",
    "SNS_MAX_SYNAPSES": "200000",
    "SNS_MAX_INSTANCES": "2000",
    "SNS_MAX_STEPS": "1000000",
    "SNS_MAX_RECORD_BYTES": "50000000",
}


class Hang(Exception):
    pass


@dataclass
class Tally:
    mutants: int = 0
    sns_error: int = 0
    ok: int = 0
    tracebacks: int = 0
    hangs: int = 0
    examples: list[str] = field(default_factory=list)
    kinds: Counter = field(default_factory=Counter)

    def line(self, name: str) -> str:
        return (
            f"{name:13s} mutants {self.mutants:6d}  SNSError {self.sns_error:6d}  ok {self.ok:6d}  "
            f"tracebacks {self.tracebacks:3d}  hangs {self.hangs:3d}"
        )


# ------------------------------------------------------------------------------------ mutations
PUNCT = list("[]{}:,-&*!|>'\"%@`#?~\t\n ") + ["\x1b", "\x00", "\x7f", "\u202e", "é", "∞", "\ufeff", "<<: *a"]
NUMBERS = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    ".nan",
    ".inf",
    "-.inf",
    "99999999999999999999999",
    "1:00",
    "0x7fffffff",
    "0o777",
    "2e10",
    "3.5",
    "'5'",
    "true",
    "null",
    "~",
    "-0",
    "1e400",
]
VALUES = [
    None,
    True,
    False,
    0,
    -1,
    1.5,
    1e308,
    float("nan"),
    float("inf"),
    "",
    "x",
    "1 mV",
    "-60 mV",
    "0 nF",
    "1e300 uS",
    "5 s",
    "0 ms",
    "-1 ms",
    "0 Hz",
    "1 rad",
    "1 N",
    "nan N",
    "inf uS",
    [],
    {},
    [1, 2],
    {"a": 1},
    [[0, 1]],
    "k*k*k",
    10**30,
    "transmission(k=2)",
    "../x.yaml",
    "/dev/zero",
    ".",
    "a" * 300,
]


def mutate_text(text: str, rng: random.Random) -> str:
    lines = text.splitlines(keepends=True) or [""]
    op = rng.randrange(9)
    if op == 0 and len(lines) > 1:
        del lines[rng.randrange(len(lines))]
    elif op == 1:
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
    elif op == 2 and len(lines) > 1:
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif op == 3:
        i = rng.randrange(len(lines))
        s = lines[i]
        k = rng.randrange(len(s) + 1)
        lines[i] = s[:k] + rng.choice(PUNCT) + s[k:]
    elif op == 4:
        i = rng.randrange(len(lines))
        s = lines[i]
        if s:
            k = rng.randrange(len(s))
            lines[i] = s[:k] + s[k + 1 :]
    elif op == 5:
        nums = list(re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", text))
        if nums:
            m = rng.choice(nums)
            return text[: m.start()] + rng.choice(NUMBERS) + text[m.end() :]
    elif op == 6:
        return text[: rng.randrange(len(text) + 1)]
    elif op == 7:
        words = re.findall(r"[A-Za-z_][A-Za-z_0-9.]*", text)
        if words:
            a, b = rng.choice(words), rng.choice(words)
            return re.sub(rf"\b{re.escape(a)}\b", b, text, count=1)
    else:
        i = rng.randrange(len(lines))
        lines[i] = (" " * rng.choice([1, 2, 4])) + lines[i] if rng.random() < 0.5 else lines[i].lstrip()
    return "".join(lines)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def mutate_data(text: str, rng: random.Random) -> str:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return mutate_text(text, rng)
    paths = [p for p in _paths(data) if p]
    if not paths:
        return mutate_text(text, rng)
    path = rng.choice(paths)
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    last = path[-1]
    op = rng.randrange(4)
    if op == 0:
        parent[last] = rng.choice(VALUES)
    elif op == 1:
        del parent[last]
    elif op == 2 and isinstance(parent, dict):
        parent[rng.choice(["x", "C", "count", "neurons", "type", last + "_", "joints", "theta"])] = (
            parent.pop(last)
        )
    else:
        other = data
        for k in rng.choice(paths)[:-1]:
            other = other[k]
        parent[last] = copy.deepcopy(other) if other is not data else rng.choice(VALUES)
    try:
        return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    except (yaml.YAMLError, RecursionError, ValueError):
        return mutate_text(text, rng)


def mutate(text: str, rng: random.Random) -> str:
    out = text
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        out = mutate_data(out, rng) if rng.random() < 0.4 else mutate_text(out, rng)
    return out


# ------------------------------------------------------------------------------------ readers
@dataclass
class Kind:
    name: str
    seeds: list[Path]  # files as they are in the repository
    target: Callable[[Path], Path]  # where a mutant of a seed is written (inside the work copy)
    read: Callable[[Path], object]  # the reader under test, given the mutated file


class Workspace:
    """A temporary copy of networks/ and of the generated design files."""

    def __init__(self) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="sns_fuzz_"))
        shutil.copytree(ROOT / "networks", self.dir / "networks")
        gen = self.dir / "generated"
        gen.mkdir()
        for f in GEN.glob("*.yaml"):
            shutil.copy(f, gen / f.name)
        body = self.dir / "body"
        body.mkdir()
        shutil.copy(ROOT / "bodies" / "simroach2" / "simroach2.yaml", body / "simroach2.yaml")
        shutil.copy(ROOT / "bodies" / "simroach2" / "design.yaml", body / "design.yaml")
        self.gen = gen
        self.body = body
        # the full body mapping with its URDF and generated params (the lead's reader, extra kinds)
        full = self.dir / "body_full"
        shutil.copytree(ROOT / "bodies" / "simroach2" / "generated", full / "generated")
        for name in ("simroach2.yaml", "simroach2.urdf"):
            shutil.copy(ROOT / "bodies" / "simroach2" / name, full / name)
        self.full = full

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)

    def extra_kinds(self) -> list[Kind]:
        """Readers outside this suite's scope (sns_compiler.body.mapping): counted, not asserted."""
        from sns_compiler.body.mapping import load_mapping

        src = ROOT / "bodies" / "simroach2"
        mapping = self.full / "simroach2.yaml"
        return [
            Kind("mapping", [src / "simroach2.yaml"], lambda s: mapping, lambda p: load_mapping(mapping)),
            Kind(
                "params",
                [src / "generated" / "params.yaml"],
                lambda s: self.full / "generated" / s.name,
                lambda p: load_mapping(mapping),
            ),
        ]

    def kinds(self) -> list[Kind]:
        from sns_compiler.compiler import compile_graph
        from sns_compiler.design import common, report, stages
        from sns_compiler.design.cli import _design_defaults
        from sns_compiler.elaborate import elaborate
        from sns_compiler.simulator import Simulator

        net_root = ROOT / "networks"
        work = self.dir / "networks"
        examples = sorted((work / "examples").glob("*.yaml"))

        def read_network(p: Path) -> object:
            graphs = [elaborate(p)]
            if p.parent.name == "lib":  # the examples instantiate the library's templates
                graphs += [elaborate(e) for e in examples]
            for g in graphs:
                net = compile_graph(g)
                Simulator(net).run(20 * (net.dt or 0.1), chunk_steps=7)
            return graphs

        params_out = self.gen / "params.yaml"

        def read_tuning(p: Path) -> object:
            data = common.read_yaml(p, "tuning.yaml", common.TuningFile)
            report.table_rows(data)
            return stages.tuned_T_max(params_out)

        return [
            Kind(
                "network",
                sorted(net_root.rglob("*.yaml")),
                lambda s: work / s.relative_to(net_root),
                read_network,
            ),
            Kind(
                "posture",
                [GEN / "posture.yaml"],
                lambda s: self.gen / s.name,
                lambda p: stages.rest_angles(params_out),
            ),
            Kind(
                "passive",
                [GEN / "passive.yaml"],
                lambda s: self.gen / s.name,
                lambda p: stages.passive_values(params_out),
            ),
            Kind("tuning", [GEN / "tuning.yaml"], lambda s: self.gen / s.name, read_tuning),
            Kind(
                "mapping_head",
                [ROOT / "bodies" / "simroach2" / "simroach2.yaml"],
                lambda s: self.body / s.name,
                lambda p: common.read_yaml(p, "mapping", common.MappingHead),
            ),
            Kind(
                "design",
                [ROOT / "bodies" / "simroach2" / "design.yaml"],
                lambda s: self.body / s.name,
                lambda p: _design_defaults(self.body / "simroach2.yaml"),
            ),
        ]


def _alarm(signum, frame):
    raise Hang


def run_kind(
    kind: Kind, n: int, rng: random.Random, timeout: float = 10.0, budget_s: float | None = None
) -> Tally:
    """``n`` mutants spread over the kind's seed files (or as many as fit in ``budget_s``)."""
    from sns_compiler.errors import SNSError

    tally = Tally()
    old_env = {k: os.environ.get(k) for k in CAPS}
    os.environ.update(CAPS)
    old = signal.signal(signal.SIGALRM, _alarm)
    t0 = time.perf_counter()
    try:
        for i in range(n):
            if budget_s is not None and time.perf_counter() - t0 > budget_s:
                break
            seed = kind.seeds[i % len(kind.seeds)]
            original = seed.read_text(encoding="utf-8")
            target = kind.target(seed)
            text = mutate(original, rng)
            target.write_text(text, encoding="utf-8", errors="surrogateescape")
            tally.mutants += 1
            signal.setitimer(signal.ITIMER_REAL, timeout)
            try:
                kind.read(target)
                tally.ok += 1
            except SNSError as exc:
                str(exc)  # the message itself must format
                tally.sns_error += 1
            except Hang:
                tally.hangs += 1
                tally.examples.append(f"HANG {seed.name}:\n{text[:2000]}")
            except Exception:  # noqa: BLE001 - this is what the fuzzer looks for
                tally.tracebacks += 1
                tally.kinds[traceback.format_exc().strip().splitlines()[-1][:120]] += 1
                if len(tally.examples) < 5:
                    tally.examples.append(
                        f"{seed.name}:\n{traceback.format_exc()}\n--- mutant ---\n{text[:3000]}"
                    )
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                target.write_text(original, encoding="utf-8")
    finally:
        signal.signal(signal.SIGALRM, old)
        for k, v in old_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return tally
