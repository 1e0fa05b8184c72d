"""Bounded, seeded mutation fuzzing of every YAML reader (issue 11): only SNSError may escape.

Mutates every YAML under networks/ (elaborated, compiled and stepped), the design tools' generated
files under bodies/simroach2/generated/, the body mapping's head and design.yaml (see
tests/hardening/fuzzlib.py). Each kind gets a time budget; the whole file stays near 20 s. The long
run with >= 10,000 mutants per kind is tests/hardening/fuzz_long.py.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "hardening"))

import fuzzlib  # noqa: E402

BUDGET_S = {"network": 7.0, "posture": 2.5, "passive": 2.5, "tuning": 4.0, "mapping_head": 2.5, "design": 1.0}


@pytest.fixture(scope="module")
def workspace():
    ws = fuzzlib.Workspace()
    yield ws
    ws.close()


@pytest.mark.parametrize("name", list(BUDGET_S))
def test_only_sns_error_escapes(workspace, name):
    kind = next(k for k in workspace.kinds() if k.name == name)
    tally = fuzzlib.run_kind(
        kind, 100_000, random.Random(f"suite-{name}"), timeout=5.0, budget_s=BUDGET_S[name]
    )
    assert tally.mutants >= 10, tally.line(name)
    assert tally.sns_error > 0  # the mutations do reach the error paths
    assert tally.tracebacks == 0 and tally.hangs == 0, tally.line(name) + "\n" + "\n\n".join(tally.examples)


def test_the_fuzzer_can_fail(workspace, monkeypatch):
    """A reader that lets a KeyError escape is counted as a traceback (the test above can fail)."""
    kind = next(k for k in workspace.kinds() if k.name == "posture")

    def broken(path):
        raise KeyError("joints")

    monkeypatch.setattr(kind, "read", broken)
    tally = fuzzlib.run_kind(kind, 3, random.Random(0))
    assert tally.tracebacks == 3 and "KeyError" in tally.examples[0]


def test_every_yaml_of_networks_and_the_generated_files_is_a_seed(workspace):
    kinds = {k.name: k for k in workspace.kinds()}
    assert kinds["network"].seeds == sorted((fuzzlib.ROOT / "networks").rglob("*.yaml"))
    generated = {p.name for p in fuzzlib.GEN.glob("*.yaml")} - {"params.yaml"}  # params: the lead's reader
    assert generated <= {s.name for k in kinds.values() for s in k.seeds}
