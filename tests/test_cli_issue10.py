"""Issue 10 at the command line: defaults from the file, refused flags, one name syntax, the
umask, the version, subcommand modules that fail to load, a tuning subset's wall time."""

from __future__ import annotations

import json
import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import cli
from sns_compiler.cli import main

ROOT = Path(__file__).resolve().parents[1]
HC = str(ROOT / "networks" / "examples" / "half_center.yaml")
TR = str(ROOT / "networks" / "examples" / "transmission.yaml")  # simulation: 0.1 ms, 400 ms
GROUP = """version: 1
neuron_types:
  nrn: {C: "5 nF"}
neurons:
  single: {type: nrn, V0: "-50 mV"}
  layer: {type: nrn, count: 8, I_bias: "1 nA"}
simulation: {dt: "0.1 ms", duration: "2 ms"}
"""


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("argv, flag, text", [
    (["--dt", "5s", "--duration", "1s"], "--dt", "the time step 5000 ms is longer than the run (1000 ms)"),
    (["--duration", "0.05ms"], "--duration", "the time step 0.1 ms is longer than the run (0.05 ms)"),
    (["--duration", "-1s"], "--duration", "--duration '-1s' is not positive"),  # no '=' needed
    (["--dt", "-.5ms"], "--dt", "--dt '-.5ms' is not positive"),
    (["--threads", "0"], "--threads", "--threads 0 is not a positive number"),
    (["--video-size", "640x480"], "--video-size", "--video-size applies to a closed-loop run only"),
    (["--body", "simroach2", "--video-fps", "10"], "--video-fps", "--video-fps applies to a video only"),
    (["--body", "nobody"], "--body", "--body 'nobody': neither a mapping file nor a shipped body"),
])
def test_run_refusals(tmp_path, capsys, argv, flag, text):
    assert main(["run", HC, "--out", str(tmp_path / "a.npz"), *argv]) == 2
    err = _err(capsys)
    assert err.startswith(f"{flag}:") and text in err, err
    assert list(tmp_path.iterdir()) == []


def test_run_takes_duration_and_out_from_the_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", TR]) == 0
    assert capsys.readouterr().out.startswith("wrote transmission.npz: 2 traces × 4001 samples, 0.400 s")
    with np.load(tmp_path / "transmission.npz") as z:
        assert z["t"][-1] == pytest.approx(400.0) and len(z["t"]) == 4001


def test_results_honour_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        assert main(["run", TR, "--duration", "1ms", "--out", str(tmp_path / "a.npz")]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.npz").stat().st_mode) == 0o640


def test_one_name_syntax_for_record_and_plot(tmp_path, capsys):
    net = tmp_path / "g.yaml"
    net.write_text(GROUP)
    out = tmp_path / "g.npz"
    argv = ["run", str(net), "--record", "layer[1:3],single", "--record", "layer[6]", "--out", str(out)]
    assert main(argv) == 0
    with np.load(out) as z:
        assert list(z["names"]) == ["layer[1]", "layer[2]", "single", "layer[6]"]
    assert main(["plot", str(out), "--names", "layer[2]", "--out", str(tmp_path / "p.png")]) == 0
    assert capsys.readouterr().out.endswith("p.png (1 traces)\n")
    assert main(["plot", str(out), "--names", "layer[5]", "--out", str(tmp_path / "q.png")]) == 2
    err = _err(capsys)
    assert "--names 'layer[5]' matches no recorded trace" in err and "layer[1], layer[2], single" in err
    assert main(["run", str(net), "--record", "layer[x]", "--out", str(out)]) == 2
    assert "'[x]' is not a member index or a slice" in _err(capsys)


def test_plot_out_with_an_unknown_format(tmp_path, capsys):
    rec = tmp_path / "a.npz"
    assert main(["run", TR, "--duration", "1ms", "--out", str(rec)]) == 0
    assert main(["plot", str(rec), "--out", str(tmp_path / "y.txt")]) == 2
    assert "unknown image format '.txt'" in _err(capsys)


def test_inspect_json_keeps_the_lists(capsys):
    assert main(["inspect", HC, "--json", "--neurons", "--synapses"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert [n["name"] for n in s["neuron_list"]] == ["hc.left", "hc.right"]
    assert s["neuron_list"][0]["C_nF"] > 0 and len(s["synapse_list"]) == s["synapses"]


def test_lib_out(tmp_path, capsys):
    assert main(["lib", "half_center", "--out", str(tmp_path / "x")]) == 2
    assert _err(capsys).startswith("--out: --out applies to 'sns lib figures --out DIR'")
    assert main(["lib", "--wrap"]) == 2
    assert main(["lib", "half_center", "--wrap", "--out", str(tmp_path / "w.yaml")]) == 0
    assert main(["validate", str(tmp_path / "w.yaml")]) == 0


def test_version(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["--version"])
    assert ei.value.code == 0 and capsys.readouterr().out.strip() == "sns-compiler 0.1.0"


def test_a_broken_subcommand_module_is_reported(monkeypatch, tmp_path, capsys):
    (tmp_path / "sns_broken_cmd.py").write_text("raise RuntimeError('half-written module')\n")
    (tmp_path / "sns_needs_dep.py").write_text("import a_package_that_is_not_installed\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(cli, "EXTRA_COMMAND_MODULES", ("sns_broken_cmd", "sns_needs_dep",
                                                       "sns_compiler.library_cli"))
    parser = cli.build_parser()
    err = capsys.readouterr().err
    assert "sns: warning: commands of sns_broken_cmd are unavailable: RuntimeError: half-written" in err
    assert "sns_needs_dep" not in err  # a missing optional package: left out, but named in --help
    needs = "Unavailable here: sns_needs_dep (needs the package 'a_package_that_is_not_installed')"
    assert needs in parser.epilog
    sys.modules.pop("sns_broken_cmd", None)
    sys.modules.pop("sns_needs_dep", None)


def test_design_flags_of_another_stage_are_refused(tmp_path, capsys):
    assert main(["design", "posture", "--budget", "50", "--figures", str(tmp_path)]) == 2
    assert "--budget applies to 'sns design tune' (or 'all') only, not to 'posture'" in _err(capsys)


def test_a_subset_never_records_its_time_as_the_full_tuning(tmp_path):
    from sns_compiler.design.tune import merge_results

    head = {"budget": 10, "refine": 0, "pi_params": {}, "workers": 1, "pi_library_sha1": "0"}
    entry = {"G_syn_P": "1 uS", "G_syn_I": "1 uS", "T_max_ext": "1 N", "T_max_flx": "1 N",
             "k_P": 1.0, "k_I": 1.0, "g_int": "0.01 uS"}
    final, partial = tmp_path / "tuning.yaml", tmp_path / "tuning.partial.yaml"
    data = merge_results(final, partial, {"J1": dict(entry)}, ["J1"], ["J0", "J1"], head, 7.0)
    assert data["wall_time_s"] is None and data["last_subset"] == {"joints": ["J1"], "wall_time_s": 7.0}
