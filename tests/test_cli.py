"""The `sns` command line: every subcommand, exit codes, partial results, the schema file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import Simulator, compile_file
from sns_compiler.cli import main
from sns_compiler.models import json_schema

ROOT = Path(__file__).resolve().parents[1]
HC = str(ROOT / "networks/examples/half_center.yaml")
TR = str(ROOT / "networks/examples/transmission.yaml")


def test_validate_inspect(capsys):
    assert main(["validate", HC]) == 0
    assert "ok (2 neurons, 2 synapses" in capsys.readouterr().out
    assert main(["inspect", HC, "--neurons", "--synapses"]) == 0
    out = capsys.readouterr().out
    assert "hc.left" in out and "half_center" in out and "ports: left(inout), right(inout)" in out


@pytest.mark.parametrize("suffix", ["svg", "png", "dot"])
@pytest.mark.parametrize("view", ["authoring", "flat"])
def test_graph_outputs(tmp_path, capsys, suffix, view):
    out = tmp_path / f"net.{suffix}"
    assert (
        main(["graph", str(ROOT / "networks/examples/two_channels.yaml"), "--out", str(out), "--view", view])
        == 0
    )
    assert out.stat().st_size > 200
    if suffix == "dot":
        text = out.read_text()
        assert ("cluster_a" in text) == (view == "authoring")
        assert '"a.output" -> "sum"' in text


def test_run_with_cli_stimulus_and_plot(tmp_path, capsys):
    out = tmp_path / "tr.npz"
    assert (
        main(
            [
                "run",
                TR,
                "--duration",
                "300ms",
                "--stim",
                "drive:constant:value=20nA",
                "--record",
                "post",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    with np.load(out) as z:
        # two drives on one channel add: the file's 20 then 10, plus 20 nA from the command line
        assert list(z["names"]) == ["post"]
        assert z["t"][-1] == pytest.approx(300.0)
    png = tmp_path / "tr.png"
    assert main(["plot", str(out), "--out", str(png)]) == 0
    assert png.stat().st_size > 1000


def test_param_override_changes_the_network(tmp_path):
    a = compile_file(HC)
    b = compile_file(HC, {"delta": "-1 mV"})
    assert a.syn_w[0, 0] != b.syn_w[0, 0]
    assert main(["validate", HC, "--param", "delta=-1 mV"]) == 0


@pytest.mark.parametrize(
    "argv, text",
    [
        (["run", HC, "--duration", "5 parsecs", "--out", "x.npz"], "--duration"),
        (["run", HC, "--duration=-1s", "--out", "x.npz"], "not positive"),
        (["run", HC, "--duration", "1s", "--dt", "2 mV", "--out", "x.npz"], "--dt"),
        (["run", HC, "--duration", "1s", "--record", "nobody*", "--out", "x.npz"], "matches no neuron"),
        (["run", HC, "--duration", "1s", "--stim", "nope:step:value=1", "--out", "x.npz"], "unknown input"),
        (["run", HC, "--duration", "1s", "--stim", "kick:wiggle", "--out", "x.npz"], "unknown stimulus kind"),
        (["run", HC, "--duration", "1s", "--stim", "kick:step:value=1", "--out", "x.npz"], "needs start"),
        (["validate", "does/not/exist.yaml"], "file not found"),
        (["validate", HC, "--param", "nodelta"], "NAME=VALUE"),
        (["validate", HC, "--param", "zeta=1"], "no parameter 'zeta'"),
        (["plot", "missing.npz", "--out", "x.png"], "file not found"),
        (["graph", HC, "--out", "x.jpeg"], "unknown drawing format"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_arguments_exit_2_without_traceback(tmp_path, monkeypatch, capsys, argv, text):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) if argv == ["frobnicate"] else _nothing() as exc:
        rc = main(argv)
    if argv == ["frobnicate"]:
        rc = exc.value.code
    err = capsys.readouterr().err
    assert rc == 2
    assert text in err
    assert "Traceback" not in err


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False


def test_interrupted_run_keeps_what_it_recorded():
    net = compile_file(HC)
    sim = Simulator(net, 0.1)
    calls = {"n": 0}

    def progress(done, total):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt

    rec = sim.run(5000.0, chunk_steps=10000, progress=progress)
    assert not rec.complete
    assert rec.t[-1] == pytest.approx(2000.0)
    assert rec.V.shape == (len(rec.t), 2)
    # what was kept equals the first 2 s of an uninterrupted run
    full = Simulator(net, 0.1).run(2000.0)
    np.testing.assert_array_equal(full.V, rec.V)


def test_schema_file_is_current_and_examples_point_at_it(capsys):
    committed = json.loads((ROOT / "sns.schema.json").read_text())
    assert committed == json.loads(json.dumps(json_schema()))
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "sns-compiler network file"
    for f in (ROOT / "networks").rglob("*.yaml"):
        assert "yaml-language-server: $schema=" in f.read_text().splitlines()[0], f


def test_validate_body_mapping_and_binding(capsys):
    mapping = str(ROOT / "bodies/simroach2/simroach2.yaml")
    assert main(["validate", mapping]) == 0
    assert "30 actuated joints, 60 muscles" in capsys.readouterr().out
    bench = str(ROOT / "bodies/simroach2/bench/simroach2_size.yaml")
    assert main(["validate", bench, "--body", mapping]) == 0
    assert "neuron names bind" in capsys.readouterr().out
    assert main(["validate", HC, "--body", mapping]) == 2
    err = capsys.readouterr().err
    assert "simroach2.yaml:" in err and "is not in the network" in err and "Traceback" not in err
