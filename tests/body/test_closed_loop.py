"""Closed loop: sensors into I_ext, motor neurons into muscles, the foot rule, recording."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.closed_loop import ClosedLoop, run_closed_loop
from sns_compiler.body.mapping import load_mapping
from sns_compiler.errors import SNSError, did_you_mean

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
BENCH_NET = ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml"


class FakeNet:
    def __init__(self, names):
        self.names = list(names)
        self._i = {n: i for i, n in enumerate(self.names)}

    def neuron_index(self, name):
        try:
            return self._i[name]
        except KeyError:
            raise SNSError.at(None, f"no neuron named '{name}'{did_you_mean(name, self.names)}",
                              "a neuron name") from None


class FakeSim:
    """The Simulator API used by the closed loop; V is set by the test."""

    def __init__(self, net, dt, V=-60.0, interrupt_at=None):
        self.net = net
        self.dt = dt
        self.I_ext = np.zeros(len(net.names))
        self.V = np.full(len(net.names), V)
        self.t = 0.0
        self.calls = 0
        self.interrupt_at = interrupt_at

    def advance(self, n):
        self.calls += 1
        if self.interrupt_at is not None and self.calls >= self.interrupt_at:
            raise KeyboardInterrupt
        self.t += n * self.dt


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def _names(mapping):
    names = {m.motor_neuron for m in mapping.muscles if m.motor_neuron}
    names |= {s.neuron for s in mapping.sensors} | {f.neuron for f in mapping.feet}
    return sorted(names)


def test_sensors_motor_neurons_and_foot_rule(mapping):
    net = FakeNet(_names(mapping))
    sim = FakeSim(net, mapping.dt_neural)
    loop = ClosedLoop(mapping, sim)
    w = loop.world
    try:
        stance = [net.neuron_index(f.neuron) for f in mapping.feet]
        sim.V[stance] = -40.0  # above stick_above (-45 mV): touching feet stick
        mn = net.neuron_index("leg_L2.ctr.mn_pos")
        sim.V[mn] = -45.0
        for _ in range(20):
            loop.step()
        assert all(w.is_stuck(f) for f in w.foot_names)
        assert sim.calls == 20  # one advance per physics step (k neural steps each)
        # joint-angle sensor: I = A·clip(θ) + B, from the angle read this step
        s = next(s for s in mapping.sensors if s.target == "L2_CTr")
        loop.sense()
        q = w.q[mapping.joints.index("L2_CTr")]
        assert sim.I_ext[net.neuron_index(s.neuron)] == pytest.approx(s.A * q + s.B, rel=1e-12)
        # contact sensor: current while touching
        c = next(s for s in mapping.sensors if s.kind == "contact" and s.target == "L2")
        i = w.foot_names.index("L2")
        expect = c.current if loop.touching[i] else 0.0
        assert sim.I_ext[net.neuron_index(c.neuron)] == expect
        # load sensor: A·load
        ld = next(s for s in mapping.sensors if s.kind == "load" and s.target == "L2")
        assert sim.I_ext[net.neuron_index(ld.neuron)] == pytest.approx(ld.A * loop.loads[i])
        # the motor neuron's voltage reached its muscle
        k = [m.name for m in mapping.muscles].index("L2_CTr.extensor")
        assert loop.V_m[k] == -45.0 and loop.body.muscles.tension[k] > 0
        # foot rule: below release_below releases
        sim.V[stance[0]] = -58.0
        loop.step()
        assert not w.is_stuck(mapping.feet[0].name)
    finally:
        w.close()


def test_unknown_neuron_points_into_the_mapping(mapping):
    names = [n for n in _names(mapping) if n != "leg_R2.fti.mn_neg"] + ["leg_R2.fti.mn_ng"]
    sim = FakeSim(FakeNet(names), mapping.dt_neural)
    with pytest.raises(SNSError) as ei:
        ClosedLoop(mapping, sim)
    d = ei.value.diagnostics[0]
    assert "leg_R2.fti.mn_neg" in d.message and "did you mean 'leg_R2.fti.mn_ng'" in d.message
    line = MAPPING.read_text().splitlines()[d.loc.line - 1]
    assert "leg_R2.fti.mn_neg" in line[d.loc.col - 1:]


def test_run_records_and_saves_atomically(mapping, tmp_path):
    sim = FakeSim(FakeNet(_names(mapping)), mapping.dt_neural, V=-40.0)
    out = tmp_path / "run.npz"
    res = run_closed_loop(None, mapping, 20.0, out=out, simulator=sim, progress=False,
                          record_every_ms=1.0)
    assert not res.interrupted and res.steps == 40  # 20 ms at 0.5 ms
    with np.load(out) as d:
        assert d["t"].shape == (21,) and d["q"].shape == (21, 30)
        assert d["tension"].shape == (21, 60) and d["stuck"].shape == (21, 6)
        assert d["stuck"][-1].all()
        assert list(d["joint_names"][:2]) == ["L1_ThC2", "L1_ThC1"]
        assert float(d["real_time_factor"]) > 0
        assert np.isfinite(d["base_pos"]).all()
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temp file left


def test_interrupted_run_keeps_what_it_recorded(mapping, tmp_path):
    sim = FakeSim(FakeNet(_names(mapping)), mapping.dt_neural, interrupt_at=12)
    out = tmp_path / "run.npz"
    res = run_closed_loop(None, mapping, 100.0, out=out, simulator=sim, progress=False)
    assert res.interrupted and res.steps == 11  # 5.5 ms at 0.5 ms
    with np.load(out) as d:
        assert bool(d["interrupted"]) and d["t"].shape == (6,)  # t = 0, 1, ..., 5 ms


def test_real_network_closed_loop(mapping, tmp_path, capsys):
    """The ~1000-neuron benchmark network on the body, with the real simulator."""
    import sns_compiler as sns

    net = sns.compile_file(BENCH_NET)
    assert 900 < net.n_neurons < 1100
    res = run_closed_loop(net, mapping, 30.0, out=tmp_path / "r.npz", progress=True)
    err = capsys.readouterr().err
    assert "real-time factor" in err
    assert res.data["stuck"][-1].all()  # stance neurons at -40 mV stick the touching feet
    res2 = run_closed_loop(net, mapping, 30.0, progress=False)
    for key in ("q", "tension", "V_mn", "base_pos"):
        assert np.array_equal(res.data[key], res2.data[key])  # deterministic


def test_video_headless(mapping, tmp_path):
    from sns_compiler.body.closed_loop import find_ffmpeg

    if find_ffmpeg() is None:
        pytest.skip("no ffmpeg (install imageio-ffmpeg)")
    sim = FakeSim(FakeNet(_names(mapping)), mapping.dt_neural, V=-40.0)
    video = tmp_path / "run.mp4"
    res = run_closed_loop(None, mapping, 100.0, video=video, simulator=sim, progress=False,
                          video_fps=30.0)
    assert res.video == video and video.stat().st_size > 1000


def test_cli_entry_point(tmp_path, capsys):
    import argparse

    from sns_compiler.body.closed_loop import run_closed_loop_cli

    out = tmp_path / "run.npz"
    args = argparse.Namespace(network=str(BENCH_NET), body=str(MAPPING), out=str(out),
                              video=None, param=None, stim=None)
    assert run_closed_loop_cli(args, 10.0, None) == 0
    assert "real-time factor" in capsys.readouterr().out
    with np.load(out) as d:
        assert d["q"].shape == (11, 30)
    with pytest.raises(SNSError) as ei:
        run_closed_loop_cli(args, 10.0, 0.05)  # the mapping's neural step is 0.1 ms
    assert "--dt" in str(ei.value)


def test_cli_stimulus_with_body_names_the_channel(tmp_path):
    import argparse

    from sns_compiler.body.closed_loop import run_closed_loop_cli

    args = argparse.Namespace(network=str(BENCH_NET), body=str(MAPPING), out=str(tmp_path / "r.npz"),
                              video=None, param=None, stim=["drive:step:value=2nA,start=1ms"])
    with pytest.raises(SNSError, match="unknown input 'drive'"):
        run_closed_loop_cli(args, 10.0, None)


def test_video_is_written_atomically_and_refuses_devices(mapping, tmp_path):
    from sns_compiler.body.closed_loop import find_ffmpeg

    if find_ffmpeg() is None:
        pytest.skip("no ffmpeg (install imageio-ffmpeg)")
    sim = FakeSim(FakeNet(_names(mapping)), mapping.dt_neural, V=-40.0)
    with pytest.raises(SNSError, match="--video"):
        run_closed_loop(None, mapping, 20.0, video="/dev/null", simulator=sim, progress=False)
    video = tmp_path / "v.mp4"
    run_closed_loop(None, mapping, 50.0, video=video, simulator=sim, progress=False)
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]  # no temporary left beside it
