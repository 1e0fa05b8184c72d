"""Seeds per instance (issue 14 item 4): unseeded random patterns derive their seed from the root
seed, the instance path and the statement index; explicit seeds (literal or a template parameter)
are used as given."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.compiler import compile_graph
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import SNSError

HEAD = """version: 1
{root_seed}
synapse_types:
  s: {{dE: "100 mV", g_max: "0.1 uS"}}
templates:
  ring:
    params: {{s: {{default: 1}}}}
    neurons:
      n: {{count: 8}}
    synapses:
      - {{from: n, to: n, type: s, pattern: {{random: {{fan_in: 2{seed}}}}}}}
instances:
  a: {{template: ring{pa}}}
  b: {{template: ring{pb}}}
"""


def _net(tmp_path: Path, seed: str = "", pa: str = "", pb: str = "", root_seed: str = "", name="n.yaml"):
    p = tmp_path / name
    p.write_text(HEAD.format(seed=seed, pa=pa, pb=pb, root_seed=root_seed))
    return elaborate(p)


def _local_pairs(g, inst: str) -> list[tuple[int, int]]:
    """(pre, post) of the synapses inside instance ``inst``, as indices local to it."""
    info = g.instances[inst]
    keep = (g.pre >= info.first) & (g.pre < info.stop)
    return sorted(zip((g.pre[keep] - info.first).tolist(), (g.post[keep] - info.first).tolist()))


def _by_hand(rng: np.random.Generator, n: int = 8, fan_in: int = 2) -> list[tuple[int, int]]:
    """The fan-in draw without self-connections, as documented: for each post j, fan_in of the
    other n − 1 neurons, indices ≥ j shifted up by one."""
    out = []
    for j in range(n):
        c = rng.choice(n - 1, size=fan_in, replace=False)
        c = np.where(c >= j, c + 1, c)
        out += [(int(i), j) for i in sorted(c)]
    return sorted(out)


def _derived(root: int, instance: str, index: int) -> np.random.Generator:
    d = hashlib.sha256(instance.encode()).digest()
    words = tuple(int.from_bytes(d[i : i + 4], "little") for i in range(0, 16, 4))
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(root, spawn_key=(*words, index))))


def test_two_instances_get_different_wiring(tmp_path):
    g = _net(tmp_path)
    a, b = _local_pairs(g, "a"), _local_pairs(g, "b")
    assert len(a) == len(b) == 16
    assert a != b
    # each is the documented derivation: root seed 0, the instance path, statement 0
    assert a == _by_hand(_derived(0, "a", 0))
    assert b == _by_hand(_derived(0, "b", 0))


def test_the_same_file_twice_gives_identical_arrays(tmp_path):
    n1 = compile_graph(_net(tmp_path, name="one.yaml"))
    n2 = compile_graph(_net(tmp_path, name="two.yaml"))
    for k in ("cls_pre", "cls_par", "indptr", "syn_cls", "syn_w", "syn_pre"):
        np.testing.assert_array_equal(getattr(n1, k), getattr(n2, k), err_msg=k)


def test_an_explicit_seed_reproduces_and_is_shared(tmp_path):
    g = _net(tmp_path, seed=", seed: 7")
    a, b = _local_pairs(g, "a"), _local_pairs(g, "b")
    assert a == b == _by_hand(np.random.Generator(np.random.PCG64(7)))


def test_the_root_seed_redraws_unseeded_patterns(tmp_path):
    g0 = _net(tmp_path)
    g5 = _net(tmp_path, root_seed="seed: 5", name="five.yaml")
    assert _local_pairs(g5, "a") == _by_hand(_derived(5, "a", 0)) != _local_pairs(g0, "a")
    g5b = _net(tmp_path, seed=", seed: 7", root_seed="seed: 5", name="five7.yaml")
    assert _local_pairs(g5b, "a") == _by_hand(np.random.Generator(np.random.PCG64(7)))


def test_a_seed_can_be_a_template_parameter(tmp_path):
    g = _net(tmp_path, seed=', seed: "s"', pa=", params: {s: 3}", pb=", params: {s: 3}")
    assert _local_pairs(g, "a") == _local_pairs(g, "b") == _by_hand(np.random.Generator(np.random.PCG64(3)))
    g = _net(tmp_path, seed=', seed: "s + 1"', pb=", params: {s: 41}")
    assert _local_pairs(g, "a") == _by_hand(np.random.Generator(np.random.PCG64(2)))
    assert _local_pairs(g, "b") == _by_hand(np.random.Generator(np.random.PCG64(42)))


@pytest.mark.parametrize(
    ("value", "where", "words"),
    [
        ("1.5", (11, 71), "'seed' must be a whole number from 0 to 2^53, found 1.5"),
        ("-2", (11, 71), "'seed' must be a whole number from 0 to 2^53, found -2"),
        # a quantity with a unit: refused at the parameter value, against its default's dimension
        ('"2 mV"', (13, 36), "parameter 's' must be a dimensionless like its default"),
    ],
)
def test_a_bad_seed_parameter_is_reported(tmp_path, value, where, words):
    with pytest.raises(SNSError) as info:
        _net(tmp_path, seed=', seed: "s"', pa=f", params: {{s: {value}}}")
    (d,) = info.value.diagnostics
    assert (d.loc.line, d.loc.col) == where and words in d.message, d
    assert "in instance 'a' of template 'ring'" in "\n".join(d.notes)
