"""Bounded memory and time (issue 11, item 3).

Each unbounded case of the issue runs in a subprocess under ``RLIMIT_AS`` (3 GiB of address space)
and a timeout, so that a regression fails fast instead of eating the machine; each must end with
exit 2, a clear message naming the limit's variable, and no traceback, within a few seconds.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HC = str(ROOT / "networks/examples/half_center.yaml")
AS_LIMIT = 3 << 30
SYN = "synapse_types:\n  s: {g_max: 0.1 uS, dE: 100 mV}\n"


def _as_limit():
    resource.setrlimit(resource.RLIMIT_AS, (AS_LIMIT, AS_LIMIT))


def sns(*args: str, env: dict[str, str] | None = None, timeout: float = 60) -> tuple[int, str, float]:
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-m", "sns_compiler.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=_as_limit,
        env=dict(os.environ, **(env or {})),
        cwd=ROOT,
    )
    return res.returncode, res.stderr + res.stdout, time.perf_counter() - t0


def refused(
    *args: str, words: tuple[str, ...], env: dict[str, str] | None = None, seconds: float = 15
) -> str:
    code, out, took = sns(*args, env=env)
    assert code == 2, out
    assert "Traceback" not in out and "MemoryError" not in out
    for w in words:
        assert w in out, out
    assert took < seconds, f"took {took:.1f} s"
    return out


def write(d: Path, name: str, text: str) -> str:
    (d / name).write_text(text)
    return str(d / name)


def test_import_dev_zero_is_refused_fast(tmp_path):
    net = write(tmp_path, "z.yaml", 'version: 1\nimports: ["/dev/zero"]\n')
    refused("validate", net, "--allow-outside", words=("z.yaml:2:11", "'/dev/zero' is a device"))
    refused("validate", net, words=("z.yaml:2:11", "outside the network's directory tree"))


def test_pattern_file_dev_zero_is_refused_fast(tmp_path):
    net = write(
        tmp_path,
        "p.yaml",
        f"version: 1\n{SYN}neurons:\n  a: {{count: 3}}\nsynapses:\n"
        "  - {from: a, to: a, type: s, pattern: {file: /dev/zero}}\n",
    )
    refused("validate", net, "--allow-outside", words=("p.yaml:7:", "is a device"))


def test_forged_npy_header_does_not_allocate(tmp_path):
    import io

    import numpy as np

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10**12, 2)})
    (tmp_path / "c.npy").write_bytes(buf.getvalue() + b"\0" * 32)
    net = write(
        tmp_path,
        "p.yaml",
        f"version: 1\n{SYN}neurons:\n  a: {{count: 3}}\nsynapses:\n"
        "  - {from: a, to: a, type: s, pattern: {file: c.npy}}\n",
    )
    refused("validate", net, words=("p.yaml:7:", "does not match the 32 stored bytes"))


def test_import_fifo_does_not_block(tmp_path):
    os.mkfifo(tmp_path / "fifo.yaml")
    net = write(tmp_path, "f.yaml", 'version: 1\nimports: ["fifo.yaml"]\n')
    refused("validate", net, words=("f.yaml:2:11", "is a FIFO"), seconds=10)
    refused("validate", str(tmp_path / "fifo.yaml"), words=("is a FIFO",), seconds=10)


def test_oversized_import_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:
        fh.truncate(200 * 2**20)  # sparse: 200 MiB that cost nothing to make
    net = write(tmp_path, "b.yaml", 'version: 1\nimports: ["big.yaml"]\n')
    refused("validate", net, words=("b.yaml:2:11", "exceeds the limit", "SNS_MAX_FILE_BYTES"))
    # the limit is overridable, and a bad value of it is a clean error
    small = write(tmp_path, "s.yaml", "version: 1\nneurons: {a: {}}\n")
    refused("validate", small, env={"SNS_MAX_FILE_BYTES": "10"}, words=("s.yaml", "SNS_MAX_FILE_BYTES"))
    refused("validate", small, env={"SNS_MAX_FILE_BYTES": "lots"}, words=("SNS_MAX_FILE_BYTES='lots'",))


def test_yaml_alias_bomb(tmp_path):
    lines = ["version: 1", "doc: &a0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, 9):
        prev = f"*a{k - 1}"
        lines.append(f"k{k}: &a{k} [{', '.join([prev] * 9)}]")
    net = write(tmp_path, "bomb.yaml", "\n".join(lines) + "\n")
    refused("validate", net, words=("bomb.yaml:1:1", "aliases expanded", "SNS_MAX_YAML_NODES"))


@pytest.mark.parametrize(
    ("leaf", "words"),
    [
        ("neurons: {n: {}}", ("1,073,741,824 neurons", "SNS_MAX_NEURONS")),
        ("doc: empty", ("2,147,483,647 instances", "SNS_MAX_INSTANCES")),
    ],
    ids=["neurons", "instances"],
)
def test_self_doubling_template(tmp_path, leaf, words):
    lines = ["version: 1", "templates:", "  t0:", f"    {leaf}"]
    for i in range(1, 31):
        lines += [
            f"  t{i}:",
            "    instances:",
            f"      a: {{template: t{i - 1}}}",
            f"      b: {{template: t{i - 1}}}",
        ]
    lines += ["instances:", "  top: {template: t30}"]
    net = write(tmp_path, "double.yaml", "\n".join(lines) + "\n")
    refused("validate", net, words=("double.yaml:1:1", *words), seconds=5)


def test_deep_acyclic_template_chain_is_not_a_cycle(tmp_path):
    lines = ["version: 1", "templates:", "  t0:", "    neurons: {n: {}}"]
    for i in range(1, 1001):
        lines += [f"  t{i}:", "    instances:", f"      a: {{template: t{i - 1}}}"]
    lines += ["instances:", "  top: {template: t1000}"]
    net = write(tmp_path, "chain.yaml", "\n".join(lines) + "\n")
    out = refused("validate", net, words=("nesting 101 levels deep", "SNS_MAX_TEMPLATE_DEPTH"))
    assert "cycle" not in out and "itself" not in out
    code, out, took = sns("validate", net, env={"SNS_MAX_TEMPLATE_DEPTH": "2000"})
    assert code == 0 and "1001 instances" in out, out


def test_too_many_neurons(tmp_path):
    net = write(tmp_path, "n.yaml", "version: 1\nneurons:\n  a: {count: 9000000}\n  b: {count: 9000000}\n")
    refused("validate", net, words=("n.yaml:1:1", "18,000,000 neurons", "SNS_MAX_NEURONS"), seconds=5)
    small = write(tmp_path, "m.yaml", "version: 1\nneurons:\n  a: {count: 6}\n")
    refused("validate", small, env={"SNS_MAX_NEURONS": "5"}, words=("m.yaml:1:1", "6 neurons"))


@pytest.mark.parametrize(
    ("pattern", "words"),
    [
        ("all_to_all", ("all_to_all between 100000 and 100000", "SNS_MAX_SYNAPSES")),
        ("{random: {p: 0.5}}", ("random p = 0.5", "SNS_MAX_SYNAPSES")),
        ("{random: {fan_in: 5000}}", ("random fan_in 5000", "SNS_MAX_SYNAPSES")),
    ],
    ids=["all_to_all", "random-p", "random-fan_in"],
)
def test_huge_synapse_statements(tmp_path, pattern, words):
    net = write(
        tmp_path,
        "a.yaml",
        f"version: 1\n{SYN}neurons:\n  a: {{count: 100000}}\n  b: {{count: 100000}}\nsynapses:\n"
        f"  - {{from: a, to: b, type: s, pattern: {pattern}}}\n",
    )
    refused("validate", net, words=("a.yaml:8:", *words))


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--duration", "1e12s"), ("1e+16 steps", "SNS_MAX_STEPS")),
        (("--duration", "1e6s"), ("needs 223.5 GiB", "SNS_MAX_RECORD_BYTES")),
        (("--duration", "1s", "--dt", "1e-30ms"), ("1e+33 steps", "SNS_MAX_STEPS")),
    ],
    ids=["1e12s", "1e6s", "dt-1e-30ms"],
)
def test_recording_is_planned_before_the_run(tmp_path, args, words):
    out = tmp_path / "r.npz"
    refused("run", HC, *args, "--out", str(out), words=words)
    assert not out.exists()


def test_record_limit_is_overridable(tmp_path):
    out = tmp_path / "r.npz"
    refused(
        "run",
        HC,
        "--duration",
        "1s",
        "--out",
        str(out),
        env={"SNS_MAX_RECORD_BYTES": "1000"},
        words=("more than the limit of 1000 B",),
    )
    code, text, _ = sns("run", HC, "--duration", "1s", "--out", str(out), env={"SNS_MAX_RECORD_BYTES": "1e6"})
    assert code == 0 and out.exists(), text


def test_deep_yaml_nesting(tmp_path):
    net = write(tmp_path, "nest.yaml", "version: 1\ndoc: " + "[" * 500 + "\n")
    refused("validate", net, words=("nest.yaml:2:", "YAML nesting is too deep"))
    net = write(tmp_path, "nest2.yaml", "version: 1\ndoc: " + "[" * 300 + "]" * 300 + "\n")
    refused("validate", net, words=("nest2.yaml:2:", "YAML nesting is too deep"))


def test_long_import_chain(tmp_path):
    for i in range(150):
        write(
            tmp_path, f"i{i}.yaml", f'version: 1\nimports: ["i{i + 1}.yaml"]\n' if i < 149 else "version: 1\n"
        )
    refused("validate", str(tmp_path / "i0.yaml"), words=("a chain of 101 imports", "SNS_MAX_IMPORT_DEPTH"))
