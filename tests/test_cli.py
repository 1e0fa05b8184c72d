"""The `sns` command line: every subcommand, exit codes, partial results, the schema file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import Simulator, compile_file
from sns_compiler.cli import main
from sns_compiler.errors import SNSError
from sns_compiler.models import json_schema
from sns_compiler.stimuli import evaluate_stimulus, load_csv, parse_cli_stimulus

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
        # 30 nA into pre at 300 ms (U_pre = 30 mV ≥ R: the synapse saturates, a = 1), so post sits at
        # the transmission's k·R: g·dE/(G_m + g) = 0.1·220/1.1 = 20 mV above rest, V = -40 mV.
        # Without the command line's 20 nA it would be a = 10/20: 0.05·220/1.05 = 10.48 mV (-49.5 mV).
        assert z["V"][-1, 0] == pytest.approx(-40.0, abs=0.05)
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
    printed = json.loads(capsys.readouterr().out)
    # the whole printed schema is the committed file, and it declares its JSON Schema dialect
    # (editors pick the validator from '$schema'; the models use the 2020-12 keywords '$defs')
    assert printed == committed
    assert printed["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert printed["title"] == "sns-compiler network file"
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


def test_schema_out_file(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["schema", "--out", str(out)]) == 0
    written = json.loads(out.read_text())
    assert written == json.loads((ROOT / "sns.schema.json").read_text())
    assert written["$schema"] == "https://json-schema.org/draft/2020-12/schema"


# --- `--stim` is applied, and a pulse repeats with its period ---------------------------------
# One passive neuron, C = 5 nF, G_m = 1 µS, E_r = -60 mV, no stimulus in the file. Under a current
# step I from t0 it relaxes as V(t) = E_r + (I/G_m)(1 - exp(-(t - t0)/τ)), τ = C/G_m = 5 ms
# (nA/µS = mV); after the step ends at t1 it decays as V(t) = E_r + (V(t1) - E_r) exp(-(t - t1)/τ).
PASSIVE = """\
version: 1
neurons:
  a: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV"}
inputs:
  drive: {targets: [a], scale: "1 nA"}
record: [a]
simulation: {dt: "0.1 ms"}
"""
TAU = 5.0


def _passive_pulse(t, value, start, width, period):
    """V of the passive neuron under a repeating pulse, summed pulse by pulse (linear system)."""
    v = np.full_like(t, -60.0)
    on = start
    while on < t[-1]:
        off = on + width
        rise = np.where(t >= on, 1 - np.exp(-(np.minimum(t, off) - on) / TAU), 0.0)
        decay = np.where(t > off, np.exp(-(t - off) / TAU), 1.0)
        v += value * rise * decay
        on += period
    return v


def _run_passive(tmp_path, *stim):
    f = tmp_path / "passive.yaml"
    f.write_text(PASSIVE)
    out = tmp_path / "p.npz"
    argv = ["run", str(f), "--duration", "300ms", "--out", str(out)]
    for s in stim:
        argv += ["--stim", s]
    assert main(argv) == 0
    with np.load(out) as z:
        return z["t"].copy(), z["V"][:, 0].copy()


def test_cli_stimulus_is_applied_with_its_period(tmp_path, capsys):
    t, v0 = _run_passive(tmp_path)
    np.testing.assert_allclose(v0, -60.0, atol=1e-9)  # no stimulus: the neuron stays at rest
    # 10 nA for 30 ms every 100 ms from 10 ms: on during [10, 40), [110, 140) and [210, 240) ms
    t, v = _run_passive(tmp_path, "drive:pulse:value=10nA,start=10ms,width=30ms,period=100ms")
    want = _passive_pulse(t, 10.0, 10.0, 30.0, 100.0)
    # dt = 0.1 ms against τ = 5 ms: the integrator and the sampling differ from the exact curve by
    # at most a step's worth of slope, 10 mV/5 ms · 0.1 ms = 0.2 mV
    np.testing.assert_allclose(v, want, atol=0.2)
    at = {ms: v[np.argmin(abs(t - ms))] for ms in (5, 39.5, 100, 139.5, 200, 239.5)}
    for ms in (39.5, 139.5, 239.5):  # ends of the three pulses: 29.5 ms ≈ 6 τ into each, ≈ -50 mV
        assert at[ms] == pytest.approx(-60 + 10 * (1 - np.exp(-29.5 / TAU)), abs=0.2), ms
    for ms in (5, 100, 200):  # before the first and between pulses (60 ms = 12 τ after): at rest
        assert at[ms] == pytest.approx(-60.0, abs=0.05), ms


def test_cli_stimuli_add_to_each_other(tmp_path, capsys):
    # two --stim steps on one channel add: 2 nA from 0 ms plus 3 nA from 100 ms -> 2 then 5 mV
    t, v = _run_passive(tmp_path, "drive:step:value=2nA,start=0ms", "drive:step:value=3,start=100ms")
    assert v[np.argmin(abs(t - 95))] == pytest.approx(-58.0, abs=0.01)  # 19 τ: settled
    assert v[-1] == pytest.approx(-55.0, abs=0.01)


def test_pulse_times_with_and_without_period():
    # evaluate_stimulus on a 1 ms grid: a pulse of width 2 ms starting at 3 ms, repeating every 5 ms
    # is on at 3, 4, 8, 9, 13, 14 ms, ..., and without a period only at 3 and 4 ms
    t = np.arange(0.0, 20.0, 1.0)
    rep = evaluate_stimulus({"kind": "pulse", "value": 1.5, "start": 3.0, "width": 2.0, "period": 5.0}, t)
    assert list(t[rep != 0]) == [3, 4, 8, 9, 13, 14, 18, 19]
    assert set(rep[rep != 0]) == {1.5}
    one = evaluate_stimulus({"kind": "pulse", "value": 1.5, "start": 3.0, "width": 2.0}, t)
    assert list(t[one != 0]) == [3, 4]
    stop = evaluate_stimulus(
        {"kind": "pulse", "value": 1.0, "start": 3.0, "width": 2.0, "period": 5.0, "stop": 10.0}, t
    )
    assert list(t[stop != 0]) == [3, 4, 8, 9]


# --- `sns compile` then `sns run FILE.snsc` reproduces the run from YAML ---------------------------
EMPTY_INSTANCE = """\
version: 1
templates:
  nothing: {doc: "a template without neurons"}
  pair:
    neurons: {x: {}, y: {}}
    synapse_types: {exc: {dE: "100 mV", g_max: "0.1 uS"}}
    synapses: [{from: x, to: y, type: exc}]
    ports: {in: {dir: in, neuron: x}}
instances:
  e: {template: nothing}
  p: {template: pair}
inputs:
  drive: {targets: [p.in], scale: "1 nA"}
stimuli:
  - {input: drive, kind: step, value: 10, start: "1 ms"}
"""


@pytest.mark.parametrize(
    "network",
    ["transmission", "two_channels", "empty_instance"],
)
def test_compiled_file_runs_like_the_yaml(tmp_path, capsys, network):
    # networks without NaP neurons (their NaP table is empty) and one with an instance of a template
    # that has no neurons (its neuron range is empty): the .snsc must load and give the same traces
    if network == "empty_instance":
        src = tmp_path / "empty_instance.yaml"
        src.write_text(EMPTY_INSTANCE)
    else:
        src = ROOT / f"networks/examples/{network}.yaml"
    snsc = tmp_path / "net.snsc"
    assert main(["compile", str(src), "-o", str(snsc)]) == 0
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    assert main(["run", str(src), "--duration", "20ms", "--out", str(a)]) == 0
    assert main(["run", str(snsc), "--duration", "20ms", "--out", str(b)]) == 0
    with np.load(a) as za, np.load(b) as zb:
        assert list(za["names"]) == list(zb["names"])
        np.testing.assert_array_equal(za["V"], zb["V"])
    if network == "empty_instance":
        with np.load(b) as zb:
            assert float(np.ptp(zb["V"])) > 1.0  # the stimulus reached the pair: not a trivial trace


def test_compiled_file_without_neurons_is_refused(tmp_path, capsys):
    """A re-sealed .snsc (valid checksum) whose neuron list is empty is refused by name."""
    from sns_compiler.compiler import _checksum

    snsc = tmp_path / "net.snsc"
    assert main(["compile", TR, "-o", str(snsc)]) == 0
    with np.load(snsc) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(data.pop("meta").tobytes())
    data["names"] = np.array([], dtype="<U1")
    meta.pop("checksum")
    meta["checksum"] = _checksum(data, meta)
    data["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    forged = tmp_path / "empty.snsc"
    with forged.open("wb") as fh:
        np.savez(fh, **data)
    capsys.readouterr()
    assert main(["run", str(forged), "--duration", "1ms", "--out", str(tmp_path / "o.npz")]) == 2
    err = capsys.readouterr().err
    assert "corrupted compiled network (no neurons)" in err and "Traceback" not in err


# --- stimulus kinds, amounts and CSV files (what `--stim` and the stimuli: section give) ----------
def test_stim_amounts_times_the_channel_scale():
    # a plain number is a multiple of the channel's scale (1.5 nA here); a current is taken as given
    st = parse_cli_stimulus("drive:step:value=2,start=0ms", ["drive"], [1.5])
    assert st["value"] == pytest.approx(3.0)
    assert parse_cli_stimulus("drive:step:value=2nA,start=0ms", ["drive"], [1.5])["value"] == 2.0
    # a slope: a current per time as given (0.01 nA/ms), a rate times the scale (0.5 /s = 5e-4 /ms)
    assert parse_cli_stimulus("drive:ramp:slope=0.01nA/ms", ["drive"], [1.5])["slope"] == pytest.approx(0.01)
    assert parse_cli_stimulus("drive:ramp:slope=0.5/s", ["drive"], [2.0])["slope"] == pytest.approx(1e-3)


def test_stim_csv_file_and_column_keys():
    st = parse_cli_stimulus("drive:csv:file=s.csv,column=b", ["drive"], [1.0])
    assert (st["kind"], st["file"], st["column"]) == ("csv", "s.csv", "b")
    # only the first '=' separates key and value: a file name may hold one
    assert parse_cli_stimulus("drive:csv:file=a=b.csv", ["drive"], [1.0])["file"] == "a=b.csv"


def test_stim_error_columns(capsys):
    # the column of --stim errors points at the offending part: "kick:wiggle" -> 'wiggle' at col 6
    with pytest.raises(SNSError) as e:
        parse_cli_stimulus("kick:wiggle", ["kick"], [1.0])
    assert (e.value.diagnostics[0].loc.line, e.value.diagnostics[0].loc.col) == (1, 6)
    # "kick:step:value=1,oops" -> the second item 'oops' starts at column 19
    with pytest.raises(SNSError) as e:
        parse_cli_stimulus("kick:step:value=1,oops", ["kick"], [1.0])
    d = e.value.diagnostics[0]
    assert (d.loc.line, d.loc.col) == (1, 19) and "'oops' is not key=value" in d.message


def test_step_and_sine_times():
    t = np.arange(0.0, 10.0, 1.0)
    step = evaluate_stimulus({"kind": "step", "value": 2.0, "start": 3.0, "stop": 6.0}, t)
    assert list(t[step != 0]) == [3, 4, 5]  # on from start (inclusive) to stop (exclusive)
    # sine given by its period: 2·sin(2π(t − 1)/8) from t = 1 ms, zero before; offset 0 by default
    t = np.array([0.0, 1.0, 3.0, 5.0, 7.0])
    s = evaluate_stimulus({"kind": "sine", "amplitude": 2.0, "period": 8.0, "start": 1.0}, t)
    np.testing.assert_allclose(s, [0.0, 0.0, 2.0, 0.0, -2.0], atol=1e-12)
    s = evaluate_stimulus({"kind": "sine", "amplitude": 1.0, "frequency": 0.25, "offset": 0.5}, t)
    np.testing.assert_allclose(s, 0.5 + np.sin(2 * np.pi * 0.25 * t), atol=1e-12)


def _csv(tmp_path, text, name="s.csv"):
    f = tmp_path / name
    f.write_text(text)
    return str(f)


def test_csv_stimulus_columns_units_and_blank_rows(tmp_path):
    # times in seconds are converted to ms; the first non-time column is the default value column;
    # blank rows are skipped; a repeated time makes a step
    f = _csv(tmp_path, "a,t_s,b\n1,0,10\n\n2,0.001,20\n3,0.001,30\n , \n")
    for cache in (None, {}):
        t, v = load_csv({"file": f}, cache)
        assert list(t) == [0.0, 1.0, 1.0] and list(v) == [1.0, 2.0, 3.0]
    t, v = load_csv({"file": f, "column": "b"})
    assert list(v) == [10.0, 20.0, 30.0]
    # interpolated between rows and scaled: at 0.5 ms halfway between 1 and 2, times 2
    got = evaluate_stimulus({"kind": "csv", "file": f, "scale": 2.0}, np.array([0.5]))
    assert got == pytest.approx([3.0])


@pytest.mark.parametrize(
    ("text", "column", "line", "col", "message"),
    [
        ("t_ms,v\n", None, 1, 1, "stimulus CSV has no data rows"),
        ("x,v\n0,1\n", None, 1, 1, "no time column in the header row"),
        ("t_ms,v\n0,1\n", "w", 1, 1, "no value column 'w' in the header row"),
        ("t_ms,v\n0,1\n1,x\n", None, 3, 1, "row 3 is not numeric"),
        ("v,t_ms\n1,0\n2,5\n3,4\n", None, 2, 2, "times are not increasing"),
    ],
)
def test_csv_stimulus_errors(tmp_path, text, column, line, col, message):
    f = _csv(tmp_path, text)
    with pytest.raises(SNSError) as e:
        load_csv({"file": f, "column": column})
    (d,) = e.value.diagnostics
    assert (Path(d.loc.file).name, d.loc.line, d.loc.col) == ("s.csv", line, col)
    assert message in d.message
