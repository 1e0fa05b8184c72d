"""`sns sweep`: the table against separate runs and analytic values, resume, interruption,
failed variants, user measures, positioned errors, the plot, a process pool and Dask."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.cli import main
from sns_compiler.sweep import runner
from sns_compiler.sweep.table import read_table
from sns_compiler.testing import Harness

ROOT = Path(__file__).resolve().parents[2]
HC = str(ROOT / "networks/examples/half_center.yaml")

PASSIVE = """version: 1
params:
  C: "5 nF"
neuron_types:
  p: {C: C, G_m: "1 uS", E_r: "-60 mV"}
neurons:
  n: {type: p}
inputs:
  in: {targets: [n], scale: "1 nA"}
simulation: {dt: "0.1 ms", duration: "300 ms"}
"""


@pytest.fixture
def passive(tmp_path):
    p = tmp_path / "passive.yaml"
    p.write_text(PASSIVE)
    return str(p)


def _rows(path):
    return sorted(read_table(path), key=lambda r: r["variant"])


def test_half_centre_periods_equal_separate_runs(tmp_path, capsys):
    out = tmp_path / "hc.csv"
    deltas = [0.05, 0.2, 1.0]
    rc = main(
        [
            "sweep",
            HC,
            "--param",
            "delta=0.05,0.2,1",
            "--measure",
            "period(hc.left)",
            "--measure",
            "amp=amplitude(hc.right)",
            "--duration",
            "4s",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    assert "3 of 3 variants (3 ok, 0 failed)" in capsys.readouterr().out
    rows = _rows(out)
    assert [r["delta"] for r in rows] == deltas
    for d, r in zip(deltas, rows, strict=True):
        res = Harness.network(HC, params={"delta": f"{d} mV"}).run("4 s")
        assert r["status"] == "ok" and r["error"] == ""
        assert r["period(hc.left)"] == res.period("hc.left")  # bit-identical run and measure
        lo, hi = res.bounds("hc.right")
        assert r["amp"] == hi - lo
        assert r["wall_s"] > 0
    # the period falls with delta (docs/equations.md: the half-centre's period grows as delta -> 0)
    assert rows[0]["period(hc.left)"] > rows[1]["period(hc.left)"] > rows[2]["period(hc.left)"] > 0


def test_stimulus_placeholders_and_analytic_passive_values(passive, tmp_path):
    """U∞ = I/G_m (1 µS: mV = nA) and the 10–90 % rise time of a step, τ·ln 9 with τ = C/G_m."""
    out = tmp_path / "p.csv"
    rc = main(
        [
            "sweep",
            passive,
            "--param",
            "C=2,5,10",
            "--param",
            "I=1:4 nA:lin2",
            "--stim",
            "in:step:value={I},start=10ms",
            "--measure",
            "rise_time(n)",
            "--measure",
            "steady(n)",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    rows = _rows(out)
    assert [(r["C"], r["I"]) for r in rows] == [(c, i) for c in (2.0, 5.0, 10.0) for i in (1.0, 4.0)]
    for r in rows:
        tau = r["C"] / 1.0
        assert r["rise_time(n)"] == pytest.approx(tau * math.log(9), rel=2e-3)
        assert r["steady(n)"] == pytest.approx(r["I"], rel=1e-6)


USER_MEASURES = '''
import math


def swing(res, name):
    """max - min of a trace and, as a second column, its mean (mV, relative to rest)."""
    u = res.u(name)
    return {"swing": float(u.max() - u.min()), "mean": float(u.mean())}


def picky(res, name):
    if res.harness.net.nrn[0][0] > 6:
        raise ValueError("C too large for this measure")
    return 1.0
'''


def test_user_measures_and_failed_rows(passive, tmp_path, monkeypatch):
    (tmp_path / "my_measures.py").write_text(USER_MEASURES)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("my_measures", None)
    out = tmp_path / "u.csv"
    rc = main(
        [
            "sweep",
            passive,
            "--param",
            "C=2,10",
            "--stim",
            "in:constant:value=3nA",
            "--measure",
            "my_measures:swing(n)",
            "--measure",
            "p=my_measures:picky(n)",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    ok, failed = _rows(out)
    assert ok["status"] == "ok" and ok["p"] == 1.0
    assert ok["my_measures:swing(n).swing"] == pytest.approx(3.0, rel=1e-6)
    assert failed["status"] == "failed" and "C too large" in failed["error"]
    assert math.isnan(failed["p"])


def test_resume_keeps_finished_rows_and_runs_the_rest(tmp_path, capsys):
    out = tmp_path / "r.csv"
    args = [
        "sweep",
        HC,
        "--param",
        "delta=0.1,0.3,1",
        "--measure",
        "period(hc.left)",
        "--duration",
        "3s",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    full = _rows(out)
    # drop the last row and mark the first: a resumed sweep keeps the mark and recomputes the last
    lines = out.read_text().splitlines()
    head, first, second = lines[0], lines[1].split(","), lines[2]
    assert head.split(",")[2] == "period(hc.left)"
    first[2] = "12345.0"
    out.write_text("\n".join([head, ",".join(first), second]) + "\n")
    capsys.readouterr()
    assert main(args) == 2
    assert "exists" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert "resuming: 2 of 3 variants" in capsys.readouterr().err
    got = _rows(out)
    assert got[0]["period(hc.left)"] == 12345.0
    assert got[1]["period(hc.left)"] == full[1]["period(hc.left)"]
    assert got[2]["period(hc.left)"] == full[2]["period(hc.left)"]


def test_interrupt_keeps_finished_rows(tmp_path, monkeypatch, capsys):
    out = tmp_path / "i.csv"
    calls = {"n": 0}
    real = runner.run_chunk

    def flaky(job, chunk):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(job, chunk)

    monkeypatch.setattr(runner, "run_chunk", flaky)
    args = [
        "sweep",
        HC,
        "--param",
        "delta=0.1,0.3,1",
        "--measure",
        "period(hc.left)",
        "--duration",
        "2s",
        "--batch",
        "1",
        "--out",
        str(out),
    ]
    assert main(args) == 130
    assert "interrupted" in capsys.readouterr().out
    assert [r["delta"] for r in _rows(out)] == [0.1]
    assert main([*args, "--resume"]) == 0
    assert [r["delta"] for r in _rows(out)] == [0.1, 0.3, 1.0]


@pytest.mark.parametrize(
    ("extra", "where", "text"),
    [
        (["--param", "delta=0:1:lin"], "--param:1:11", "unknown range kind"),
        (["--param", "delta=0.1,x mV"], "--param:1:11", "x mV"),
        (["--param", "dleta=0.1,0.2"], "--param:1:1", "did you mean 'delta'"),
        (["--param", "delta=0.1:0.2 ms:lin2"], "--param:1:7", "values in mV"),
        (["--param", "delta=0.1", "--stim", "kick:constant:value={drive}"], "--stim:1:21", "{drive}"),
        (["--param", "delta=0.1", "--measure", "period(hc.lfet)"], "--measure:1:8", "no neuron named"),
        (["--param", "delta=0.1", "--measure", "perod(hc.left)"], "--measure:1:1", "did you mean 'period'"),
        (["--param", "delta=0.1", "--measure", "speed"], "--measure:1:1", "measures a walk"),
        (["--param", "delta=0.1", "--sample", "sobol"], "--sample:1:1", "random:N or sobol:N"),
    ],
)
def test_bad_input_is_one_positioned_message(tmp_path, capsys, extra, where, text):
    args = ["sweep", HC, "--duration", "1s", "--out", str(tmp_path / "x.csv"), *extra]
    if "--measure" not in extra:
        args += ["--measure", "period(hc.left)"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(where + ": "), err
    assert text in err and "Traceback" not in err
    assert not (tmp_path / "x.csv").exists()


def test_bad_out_formats(tmp_path, capsys):
    assert (
        main(
            [
                "sweep",
                HC,
                "--param",
                "delta=0.1",
                "--measure",
                "period(hc.left)",
                "--out",
                str(tmp_path / "x.json"),
            ]
        )
        == 2
    )
    assert "unknown table format '.json'" in capsys.readouterr().err


def test_plot_and_sample(tmp_path, capsys):
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    rc = main(
        [
            "sweep",
            HC,
            "--param",
            "delta=0.05:1:log",
            "--sample",
            "sobol:4",
            "--seed",
            "2",
            "--measure",
            "frequency(hc.left)",
            "--duration",
            "6s",
            "--out",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert rc == 0
    rows = _rows(out)
    assert len(rows) == 4 and all(0.05 <= r["delta"] <= 1 for r in rows)
    assert all(r["frequency(hc.left)"] > 0 for r in rows)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote " + str(png) in capsys.readouterr().out


def _comparable(rows):
    """Rows without the wall time, NaN as a string (so that equal tables compare equal)."""
    return [{k: ("nan" if v != v else v) for k, v in r.items() if k != "wall_s"} for r in rows]


def test_process_pool_gives_the_same_table(tmp_path):
    base = ["sweep", HC, "--param", "delta=0.2,0.4,0.7,1", "--measure", "period(hc.left)", "--duration", "4s"]
    assert main([*base, "--out", str(tmp_path / "a.csv")]) == 0
    assert main([*base, "--out", str(tmp_path / "b.csv"), "--workers", "2"]) == 0
    a, b = _rows(tmp_path / "a.csv"), _rows(tmp_path / "b.csv")
    assert _comparable(a) == _comparable(b)


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    base = [
        "sweep",
        HC,
        "--param",
        "delta=0.2,0.4,0.7,1",
        "--measure",
        "period(hc.left)",
        "--duration",
        "4s",
        "--batch",
        "2",
    ]
    assert main([*base, "--out", str(tmp_path / "a.csv")]) == 0
    # one worker process on 127.0.0.1 (gentle on a shared machine), reached over TCP like a real cluster
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        rc = main([*base, "--out", str(tmp_path / "d.csv"), "--scheduler", cluster.scheduler_address])
    assert rc == 0
    a, d = _rows(tmp_path / "a.csv"), _rows(tmp_path / "d.csv")
    assert _comparable(a) == _comparable(d)
    assert np.isfinite([r["period(hc.left)"] for r in d]).all()


def test_parquet_roundtrip(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "t.parquet"
    assert (
        main(
            [
                "sweep",
                HC,
                "--param",
                "delta=0.1,1",
                "--measure",
                "period(hc.left)",
                "--duration",
                "2s",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = _rows(out)
    assert [r["delta"] for r in rows] == [0.1, 1.0] and all(r["status"] == "ok" for r in rows)


def test_instance_parameter_equals_an_edited_file(tmp_path):
    """INSTANCE.NAME sweeps a template parameter; the result equals a file with that default."""
    out = tmp_path / "t.csv"
    assert (
        main(["sweep", HC, "--param", "hc.tau_h_max=150,600 ms", "--measure", "period(hc.left)",
              "--duration", "8s", "--out", str(out)])
        == 0
    )  # fmt: skip
    rows = _rows(out)
    text = Path(HC).read_text()
    assert 'tau_h_max: {default: "300 ms"' in text
    for r in rows:
        edited = tmp_path / f"hc_{r['hc.tau_h_max']:.0f}.yaml"
        edited.write_text(
            text.replace('tau_h_max: {default: "300 ms"', f'tau_h_max: {{default: "{r["hc.tau_h_max"]!r} ms"')
        )
        res = Harness.network(str(edited)).run("8 s")
        assert r["period(hc.left)"] == res.period("hc.left")
    # a slower inactivation, a longer period
    assert rows[1]["period(hc.left)"] > 1.5 * rows[0]["period(hc.left)"]


@pytest.mark.slow
def test_closed_loop_variants_equal_separate_walks(tmp_path):
    """--body: each variant is one closed-loop run; its gait measures equal a run of its own."""
    pytest.importorskip("pybullet")
    from sns_compiler import compile_file
    from sns_compiler.body.closed_loop import run_closed_loop
    from sns_compiler.body.gait import summarize
    from sns_compiler.body.mapping import load_mapping

    net_file = str(ROOT / "networks/simroach2/simroach2.yaml")
    body = str(ROOT / "bodies/simroach2/simroach2.yaml")
    out = tmp_path / "w.csv"
    rc = main(["sweep", net_file, "--body", body, "--param", "stance_gain=0.25,0.3",
               "--measure", "distance(t0=0.1)", "--measure", "duty(t0=0.1)", "--duration", "0.4s",
               "--out", str(out)])  # fmt: skip
    assert rc == 0
    rows = _rows(out)
    mp = load_mapping(body)
    feet = [f.name for f in mp.feet]
    for r in rows:
        assert r["status"] == "ok", r["error"]
        net = compile_file(net_file, {"stance_gain": repr(r["stance_gain"])})
        res = run_closed_loop(net, mp, 400.0, progress=False)
        s = summarize(res.data, feet, 0.1)
        assert r["distance(t0=0.1)"] == s.distance
        assert all(r[f"duty(t0=0.1).{f}"] == s.duty[f] for f in feet)


def test_resume_refuses_a_table_of_another_sweep(tmp_path, capsys):
    out = tmp_path / "o.csv"
    base = ["sweep", HC, "--param", "delta=0.1,1", "--measure", "period(hc.left)", "--out", str(out)]
    assert main([*base, "--duration", "2s"]) == 0
    capsys.readouterr()
    assert main([*base, "--duration", "3s", "--resume"]) == 2
    assert "rows of another sweep" in capsys.readouterr().err
    other = ["sweep", HC, "--param", "delta=0.1,0.5", "--measure", "period(hc.left)", "--out", str(out)]
    assert main([*other, "--duration", "2s", "--resume"]) == 2
    assert "not in this sweep" in capsys.readouterr().err
    assert [r["delta"] for r in _rows(out)] == [0.1, 1.0]  # left as it was
    assert main([*base, "--duration", "2s", "--resume"]) == 0


def test_compiled_network_sweeps_stimulus_placeholders_only(tmp_path, capsys):
    snsc = tmp_path / "hc.snsc"
    assert main(["compile", HC, "-o", str(snsc)]) == 0
    out = tmp_path / "c.csv"
    args = ["sweep", str(snsc), "--measure", "period(hc.left)", "--duration", "4s", "--out", str(out)]
    assert main([*args, "--param", "drive=0,0.1", "--stim", "kick:constant:value={drive}"]) == 0
    assert [r["drive"] for r in _rows(out)] == [0.0, 0.1]
    capsys.readouterr()
    assert main([*args, "--param", "delta=0.1", "--force"]) == 2
    assert "a compiled .snsc keeps no parameters" in capsys.readouterr().err


def test_plain_progress_line_with_eta(monkeypatch):
    """Without tqdm: 'sweep: done/total variants (pct), failed, elapsed, ETA' lines."""
    import builtins
    import io

    real_import = builtins.__import__

    def no_tqdm(name, *a, **kw):
        if name == "tqdm":
            raise ImportError(name)
        return real_import(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    stream = io.StringIO()
    bar = runner.Progress(4, already=1, stream=stream)
    assert bar.bar is None
    bar.update([{"status": "ok"}])
    bar.last = 0.0
    bar.update([{"status": "failed"}, {"status": "ok"}])
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("sweep: 2/4 variants (50 %), 0 failed,") and "ETA" in lines[0]
    assert lines[-1].startswith("sweep: 4/4 variants (100 %), 1 failed,") and lines[-1].endswith("ETA 0.0 s")


def test_only_measured_neurons_are_recorded_without_a_record_list(tmp_path, monkeypatch):
    (tmp_path / "two.yaml").write_text(
        PASSIVE.replace("  n: {type: p}", "  n: {type: p}\n  other: {type: p}")
    )
    seen = {}
    real = runner.run_chunk

    def spy(job, chunk):
        seen["record"] = job.record
        return real(job, chunk)

    monkeypatch.setattr(runner, "run_chunk", spy)
    out = tmp_path / "r.csv"
    assert main(["sweep", str(tmp_path / "two.yaml"), "--param", "C=2,5", "--measure", "steady(n)",
                 "--out", str(out)]) == 0  # fmt: skip
    assert seen["record"] == ["n"]
    assert all(r["status"] == "ok" for r in _rows(out))


def test_batches_of_variants_with_own_weights_stay_within_the_weight_budget(tmp_path, monkeypatch,
                                                                          batch_sizes):
    sizes = batch_sizes
    monkeypatch.setattr(runner, "WEIGHT_BYTES", 2 * 16 * 2)  # two variants of the 2-synapse CPG
    base = ["--measure", "period(hc.left)", "--duration", "2s"]
    # delta sets the inhibitory g_max: every variant has weights of its own -> batches of 2
    assert (
        main(["sweep", HC, "--param", "delta=0.1,0.2,0.3,0.4,0.5", *base, "--out", str(tmp_path / "a.csv")])
        == 0
    )
    assert sizes == [2, 2]  # and the fifth variant alone, in a Simulator
    sizes.clear()
    # a stimulus placeholder leaves the weights shared -> one batch
    args = ["--param", "drive=0,0.1,0.2,0.3,0.4", "--stim", "kick:constant:value={drive}"]
    assert main(["sweep", HC, *args, *base, "--out", str(tmp_path / "b.csv")]) == 0
    assert sizes == [5]


def test_unreachable_scheduler_is_one_positioned_error(capsys, tmp_path):
    """Both commands that take --scheduler connect through sns_compiler.dask_client: an address
    with nothing listening is exit 2 and one message naming it."""
    pytest.importorskip("distributed")
    from sns_compiler.cli import main as sns_main

    rc = sns_main(["sweep", str(ROOT / "networks" / "examples" / "half_center.yaml"), "--param",
                   "delta=0.1,0.2", "--measure", "period(hc.left)", "--duration", "100ms",
                   "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "t.csv")])
    err = capsys.readouterr().err
    assert rc == 2 and "--scheduler tcp://127.0.0.1:9: cannot connect" in err and "Traceback" not in err
    assert not (tmp_path / "t.csv").exists()
