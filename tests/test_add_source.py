"""The in-memory front door: Loader.add_source (issue 14 item 3).

A front end (an importer, the test harness) hands over a network as a model with the positions of
its values in its own source; the network elaborates exactly as the same network read from YAML,
and every error names the front end's source, line and column.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from sns_compiler.compiler import compile_graph
from sns_compiler.elaborate import elaborate, elaborate_source
from sns_compiler.errors import SNSError
from sns_compiler.loader import Loader
from sns_compiler.models import NetworkFile
from sns_compiler.testing import Harness
from sns_compiler.yamlio import Marks

ROOT = Path(__file__).resolve().parents[1]
NET = {
    "version": 1,
    "imports": ["lib/transmission.yaml"],
    "neuron_types": {"n": {"C": "5 nF", "G_m": "1 uS"}},
    "synapse_types": {"exc": {"dE": "160 mV", "g_max": "0.2 uS"}},
    "neurons": {"a": {"type": "n"}, "b": {"type": "n", "count": 3}},
    "instances": {"t": {"template": "transmission", "params": {"k": 0.5}}},
    "synapses": [{"from": "a", "to": "b", "type": "exc"}, {"from": "b[0]", "to": "t.in", "type": "exc"}],
    "inputs": {"drive": {"targets": ["a"], "scale": "2 nA"}},
}


def _arrays(net) -> dict[str, np.ndarray]:
    keys = ("nrn", "E_r", "V0", "R", "cls_pre", "cls_par", "indptr", "syn_cls", "syn_w", "nap_par", "ch_idx")
    return {k: getattr(net, k) for k in keys}


def test_a_model_elaborates_as_the_same_yaml(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "transmission.yaml").write_text((ROOT / "networks/lib/transmission.yaml").read_text())
    f = tmp_path / "net.yaml"
    f.write_text(yaml.safe_dump(NET, sort_keys=False))
    from_file = compile_graph(elaborate(f))
    loader = Loader()
    src = loader.add_source(NetworkFile.model_validate(NET), None, "robot.asim", base=tmp_path)
    from_model = compile_graph(elaborate_source(loader, src))
    assert from_model.names == from_file.names
    for k, a in _arrays(from_file).items():
        np.testing.assert_array_equal(_arrays(from_model)[k], a, err_msg=k)
    assert "robot.asim" in from_model.meta["sources"]


def test_errors_name_the_front_ends_source_line_and_column(tmp_path):
    data = {"version": 1, "neurons": {"a": {"C": "0 nF"}, "b": {"G_m": "2 mV"}}}
    marks = Marks(
        "ignored.yaml",
        values={("neurons", "a", "C"): (12, 5), ("neurons", "b", "G_m"): (20, 9)},
        keys={("neurons", "a"): (11, 3), ("neurons", "b"): (19, 3)},
    )
    loader = Loader()
    src = loader.add_source(data, marks, "robot.asim", base=tmp_path)
    with pytest.raises(SNSError) as info:
        elaborate_source(loader, src)
    got = {(d.loc.file, d.loc.line, d.loc.col): d.message for d in info.value.diagnostics}
    assert got[("robot.asim", 12, 5)] == "'C' must be > 0, found 0 nF"
    # the text position inside the value: the importer's column (no quote in its source)
    assert "must be a conductance" in got[("robot.asim", 20, 9)]


def test_schema_errors_of_plain_data_are_at_the_marks(tmp_path):
    data = {"version": 1, "neurons": {"a": {"C": "5 nF", "colour": "red"}}}
    marks = Marks("x", values={("neurons", "a", "colour"): (7, 2)}, keys={("neurons", "a", "colour"): (7, 2)})
    with pytest.raises(SNSError) as info:
        Loader().add_source(data, marks, "robot.asim", base=tmp_path)
    (d,) = info.value.diagnostics
    assert (d.loc.file, d.loc.line, d.loc.col) == ("robot.asim", 7, 2) and "colour" in d.message


def test_imports_are_relative_to_the_base_and_names_are_unique(tmp_path):
    loader = Loader()
    with pytest.raises(SNSError) as info:
        loader.add_source(NET, None, "robot.asim", base=tmp_path)  # no lib/ under tmp_path
    assert "lib/transmission.yaml' not found" in str(info.value)
    assert info.value.diagnostics[0].loc.file == "robot.asim"
    loader.add_source({"version": 1, "neurons": {"a": {}}}, None, "one", base=tmp_path)
    with pytest.raises(SNSError, match="added twice"):
        loader.add_source({"version": 1, "neurons": {"a": {}}}, None, "one", base=tmp_path)


def test_the_harness_writes_no_temporary_file(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the harness wrote a temporary file")

    monkeypatch.setattr(tempfile, "TemporaryDirectory", refuse)
    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    h = Harness.template(ROOT / "networks/lib/transmission.yaml", "transmission", params={"k": 1})
    res = h.run("300 ms", drive={"in": ("step", "20 nA", "50 ms")})
    # transmission with k = 1: U_out = k·U_in at steady state, U_in = 20 nA / 1 uS = 20 mV
    res.assert_steady("out", "20 mV", tol="0.05 mV")
    with pytest.raises(SNSError) as info:
        Harness.template(ROOT / "networks/lib/transmission.yaml", "transmission", params={"k": "2 mV"})
    assert info.value.diagnostics[0].loc.file == "<harness transmission.yaml:transmission>"
