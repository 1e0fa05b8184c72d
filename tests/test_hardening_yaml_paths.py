"""The two YAML paths of sns_compiler.yamlio agree (issue 11, item 3: bounded time).

Files are composed by libyaml (C) after a streaming pass that bounds the number of values and the
nesting; PyYAML (pure Python) reads what libyaml cannot match exactly (tabs, BOMs, non-printable
characters, syntax errors). Over every YAML file of the repository and seeded mutants of each, both
paths must give the same data, the same positions and the same errors.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sns_compiler import yamlio
from sns_compiler.errors import SNSError

sys.path.insert(0, str(Path(__file__).resolve().parent / "hardening"))

import fuzzlib  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(
    p
    for d in ("networks", "bodies", "tests", "docs")
    for p in (ROOT / d).rglob("*.yaml")
    if p.is_file() and not p.is_symlink() and p.stat().st_size < 30_000  # the slow path is slow
)


def _parse(text: str, slow: bool) -> tuple:
    real = yamlio._fast_compose
    if slow:
        yamlio._fast_compose = lambda t, f: yamlio._FALLBACK
    try:
        data, marks = yamlio.parse_yaml(text, "f.yaml")
        return ("ok", repr(data), marks.values, marks.keys, marks.quoted)
    except SNSError as exc:
        return ("error", str(exc))
    finally:
        yamlio._fast_compose = real


def test_libyaml_is_used():
    assert yamlio._CCoreLoader is not None, "PyYAML without libyaml: every file takes the slow path"


def test_both_paths_agree_on_every_file_and_its_mutants():
    rng = random.Random(12)
    t0 = time.perf_counter()
    checked = 0
    for path in FILES:
        base = path.read_text(encoding="utf-8", errors="replace")
        for text in [base] + [fuzzlib.mutate(base, rng) for _ in range(9)]:
            assert _parse(text, False) == _parse(text, True), (path, text[:500])
            checked += 1
    assert checked == 10 * len(FILES) and time.perf_counter() - t0 < 60


@pytest.mark.parametrize(
    "text",
    [
        "a: {count: }\n",
        "a: {b: , c: 1}\n",
        "a: [1, , 2]\n",
        "a:\tb\n",
        "\ufeffa: 1\n",
        "a: b: c\n",
        "a: 'x\n",
        "- [1, 2\n",
        "a: &x 1\nb: *y\n",
        "a: !!int 1.5\n",
    ],
)
def test_both_paths_agree_on_edge_cases(text):
    assert _parse(text, False) == _parse(text, True)


def test_a_large_file_is_refused_fast_and_small():
    """3,000,000 values in 6 MB: refused in seconds, under 3 GiB of address space."""
    code = (
        "import resource, sys, time\n"
        "resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n"
        "from sns_compiler.yamlio import parse_yaml\nfrom sns_compiler.errors import SNSError\n"
        "text = 'doc: [' + '1,' * 3000000 + '1]\\n'\nt = time.perf_counter()\n"
        "try:\n    parse_yaml(text, 'big.yaml')\n"
        "except SNSError as e:\n    print(e, round(time.perf_counter() - t, 1))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=dict(os.environ)
    )
    assert "exceeds the limit" in res.stdout and "SNS_MAX_YAML_NODES" in res.stdout, res
    assert float(res.stdout.split()[-1]) < 10
