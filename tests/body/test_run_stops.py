"""A closed-loop run that fails says so: flip, height band, non-finite state; saturation count."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np
import pytest
from test_closed_loop import FakeNet, FakeSim, _names  # tests/body is on sys.path (rootdir import)

from sns_compiler.body.closed_loop import EXIT_FAILED, run_closed_loop, run_closed_loop_cli
from sns_compiler.body.mapping import load_mapping
from sns_compiler.body.scripted_gait import tripod_network

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"


@pytest.fixture(scope="module")
def mapping():
    """The shipped mapping on PyBullet: its stick constraints are capped at world.foot_max_force,
    so the fighting stand below saturates them and rolls over. MuJoCo's foot constraints have no
    cap (docs/closed-loop.md, "The MuJoCo engine") and hold the same stand."""
    return load_mapping(MAPPING).on_engine("pybullet")


def _fighting_stand(mapping, path: Path) -> Path:
    """All six feet stuck for good and the PI integrators left on: through the closed chain the
    integrators fight each other and wind up, the stick constraints saturate and the body
    rolls over (a run made to flip on purpose)."""
    text = tripod_network(mapping, 6.0, amplitude=0.0, lift=0.0, duration_ms=3000)
    text = re.sub(r'start: "[0-9.e+-]+ ms", width: "[0-9.e+-]+ ms"', 'start: "0 ms", width: "1e6 ms"', text)
    text = "\n".join(line for line in text.splitlines() if "type: reset}" not in line) + "\n"
    text = text.replace("    synapses:\n    ports:", "    ports:")
    path.write_text(text)
    return path


def test_flip_stops_the_run_and_keeps_the_recording(mapping, tmp_path):
    import dataclasses

    import sns_compiler as sns

    net = sns.compile_file(_fighting_stand(mapping, tmp_path / "fight.yaml"))
    # with the mapping's band (0.3-4 cm) the collapse stops the run first (next test); a wide
    # band lets it go on until the body rolls over
    wide = dataclasses.replace(mapping, height_band=(0.05, 10.0))
    res = run_closed_loop(net, wide, 3000.0, stick_at_start=True, progress=False, out=tmp_path / "r.npz")
    assert res.failure is not None and "flipped" in res.failure
    assert res.sim_time < 2.9  # stopped early
    assert res.saturations > 0  # the stick constraints hit their cap before the flip
    with np.load(tmp_path / "r.npz") as d:
        assert str(d["failure"]) == res.failure
        assert d["t"][-1] == pytest.approx(float(d["failed_at"]))  # both in ms (recording format 2)
        assert int(d["foot_cap_saturations"]) == res.saturations
        assert len(d["t"]) > 100  # what was computed before the flip is kept


def test_cli_exit_code_of_a_failed_run(mapping, tmp_path, capsys, pybullet_mapping_text):
    net = _fighting_stand(mapping, tmp_path / "fight.yaml")
    out = tmp_path / "run.npz"
    body = tmp_path / "pybullet.yaml"
    body.write_text(pybullet_mapping_text)
    assert load_mapping(body).engine == "pybullet"
    args = argparse.Namespace(network=str(net), body=str(body), out=str(out), video=None, param=None,
                              stim=None)
    # the CLI does not stick the feet at start: the stance neurons do, on touching feet
    assert run_closed_loop_cli(args, 3000.0, None) == EXIT_FAILED == 3
    printed = capsys.readouterr()
    assert "FAILED" in printed.out and "the thorax left its height band" in printed.out
    assert "foot-force-cap saturations" in printed.err
    assert out.exists()


class NaNSim(FakeSim):
    def advance(self, n):
        super().advance(n)
        if self.calls >= 7:
            self.V[3] = np.nan


def test_non_finite_neuron_stops_the_run(mapping):
    names = _names(mapping)
    sim = NaNSim(FakeNet(names), mapping.dt_neural, V=-40.0)
    res = run_closed_loop(None, mapping, 100.0, simulator=sim, progress=False)
    assert res.failure == f"neuron '{names[3]}' is not finite"
    assert res.steps == 8  # the first check after the NaN (every 1 ms = 2 physics steps)


def test_infinite_values_stop_the_run_and_large_finite_ones_do_not(mapping):
    """ClosedLoop.check: ±inf in neurons stops the run, naming the first; finite values whose
    sum would overflow do not."""
    names = _names(mapping)

    class InfSim(FakeSim):
        def advance(self, n):
            super().advance(n)
            if self.calls >= 3:
                self.V[5] = np.inf
                self.V[6] = -np.inf

    res = run_closed_loop(None, mapping, 100.0, simulator=InfSim(FakeNet(names), mapping.dt_neural, V=-40.0),
                          progress=False)
    assert res.failure == f"neuron '{names[5]}' is not finite" and res.steps == 4

    class HugeSim(FakeSim):
        def advance(self, n):
            super().advance(n)
            self.V[5] = self.V[6] = 1e308  # finite, but their sum is not

    res = run_closed_loop(None, mapping, 10.0, simulator=HugeSim(FakeNet(names), mapping.dt_neural, V=-40.0),
                          progress=False)
    assert res.failure is None and res.steps == 20


def test_height_band_from_the_mapping(mapping, tmp_path):
    import dataclasses

    low = dataclasses.replace(mapping, height_band=(1.5, 4.0))  # the body stands at ~1.1 cm
    sim = FakeSim(FakeNet(_names(mapping)), mapping.dt_neural, V=-40.0)
    res = run_closed_loop(None, low, 50.0, simulator=sim, progress=False)
    assert res.failure is not None and "height band" in res.failure and res.steps == 2
