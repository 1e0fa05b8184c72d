"""The twelve public AnimatLab files: every one imports and validates; SimpleCPG's periods and the
designed gains of the signal transmission and modulation projects. Skipped without the files."""

from __future__ import annotations

from pathlib import Path

import animatlab_reference as ref  # noqa: I001 (tests/importers is on sys.path)
import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.importers.animatlab import import_file, read_project, write_outputs
from sns_compiler.importers.animatlab.mapping import map_project

SHARED = Path(__file__).resolve().parents[3] / "shared" / "animatlab"
FILES = sorted(SHARED.glob("*.a*")) if SHARED.is_dir() else []
pytestmark = pytest.mark.skipif(len(FILES) < 12, reason="the public AnimatLab files are not present")

#: AnimatLab's CPG periods (s) at each speed drive (nA), from the issue
CPG_PERIODS = {4.0: 1.731, 8.0: 1.352, 12.0: 1.172, 20.0: 0.959}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_file_imports_and_validates(tmp_path, path):
    r = import_file(path)
    assert r.outputs
    for p in write_outputs(r, tmp_path / f"{path.stem}.yaml"):
        g = sns.load_graph(p)
        assert g.n_neurons > 0
    assert r.coverage.mapped.get("neuron", 0) > 0


def steady_period(t_ms: np.ndarray, v: np.ndarray) -> float:
    """Median interval (s) between upward crossings of −40 mV that start after 7 s (the file's
    phase-reset stimulus at 5.2–5.4 s has passed)."""
    up = np.flatnonzero((v[:-1] < -40.0) & (v[1:] >= -40.0))
    tc = t_ms[up + 1] / 1000.0
    d = np.diff(tc)[tc[:-1] > 7.0]
    return float(np.median(d)) if len(d) else float("nan")


def cpg_run(tmp_path: Path, drive: float):
    proj = read_project(SHARED / "SimpleCPG_Standalone.asim")
    mod = proj.modules[0]
    speed = next(n for n in mod.neurons if n.name == "CPG Speed")
    speed.tonic_nA = drive
    outs, _ = map_project(proj)
    path = tmp_path / "cpg.yaml"
    path.write_text(outs[0].text)
    rec = sns.Simulator(sns.compile_file(path)).run(14000.0, record=["Ext_HC", "Flx_HC"])
    t, V = ref.run(proj, mod, 14.0)
    hc = next(n.id for n in mod.neurons if n.name == "Ext HC")
    return rec["Ext_HC"][1:], t, V[hc]


@pytest.mark.parametrize("drive", sorted(CPG_PERIODS))
def test_simple_cpg_periods(tmp_path, drive):
    ours, t, animatlab = cpg_run(tmp_path, drive)
    p_ours, p_ref = steady_period(t, ours), steady_period(t, animatlab)
    print(
        f"drive {drive:g} nA: ours {p_ours:.4f} s, AnimatLab's update {p_ref:.4f} s, "
        f"issue {CPG_PERIODS[drive]} s"
    )
    # the numpy transcription reproduces AnimatLab's figures (given to 1 ms)
    assert p_ref == pytest.approx(CPG_PERIODS[drive], abs=6e-4)
    assert p_ours == pytest.approx(p_ref, rel=1e-4)
    assert p_ours == pytest.approx(CPG_PERIODS[drive], rel=2e-3)
    # traces: the whole 14 s within 1e-3 mV (measured ≤ 2.7e-4 mV: AnimatLab's single-precision
    # fields; both gates have AnimatLab's voltage-dependent τ)
    assert np.max(np.abs(ours - animatlab)) < 1e-3


@pytest.mark.parametrize("drive", [0.0, 2.0])
def test_simple_cpg_locks_without_enough_drive(tmp_path, drive):
    ours, t, animatlab = cpg_run(tmp_path, drive)
    late = t > 7000.0
    assert np.ptp(ours[late]) < 0.01 and np.ptp(animatlab[late]) < 0.01
    assert np.max(np.abs(ours - animatlab)) < 1e-3


def gain_run(
    tmp_path: Path, name: str, drives: dict[str, float], duration_ms: float, own_drive: bool = False
):
    proj = read_project(SHARED / name)
    mod = proj.modules[0]
    if own_drive:
        _, cov = map_project(proj)
        assert [u.element.name for u in cov.unmapped["stimulus"]] == ["Stimulus_1"]
        proj.stimuli = []
    for n in mod.neurons:
        if n.name in drives:
            n.tonic_nA = drives[n.name]
    outs, cov = map_project(proj)
    path = tmp_path / "net.yaml"
    path.write_text(outs[0].text)
    rec = sns.Simulator(sns.compile_file(path)).run(duration_ms)
    t, V = ref.run(proj, mod, duration_ms / 1000.0)
    ids = {n.name: n.id for n in mod.neurons}
    return outs[0], rec, V, ids, cov


def test_signal_transmission_gain_is_one(tmp_path):
    """g = 0.1 µS, E_syn = 160 mV (dE = 220 mV), range 20 mV: U_post = g·dE/(G_m + g) = 20 mV at
    U_pre = 20 mV, the designed gain 1. The file's own (cosine) stimulus is not imported; the
    presynaptic neuron is driven with 20 nA instead."""
    out, rec, V, ids, cov = gain_run(tmp_path, "SignalTransmission.aproj", {"1": 20.0}, 200.0, own_drive=True)
    u_pre, u_post = rec["n1"][-1] + 60.0, rec["n2"][-1] + 60.0
    print(f"signal transmission: U_pre {u_pre:.6f} mV, U_post {u_post:.6f} mV, gain {u_post / u_pre:.6f}")
    assert u_pre == pytest.approx(20.0, abs=1e-6)
    assert u_post / u_pre == pytest.approx(1.0, abs=1e-6)
    assert V[ids["2"]][-1] + 60.0 == pytest.approx(u_post, abs=1e-5)


def test_signal_modulation_divides_by_four(tmp_path):
    """A shunting synapse (E_syn = rest, g = 3 µS) from a neuron ramped 0 → 20 nA over 10 s onto a
    neuron held at 20 mV by its 20 nA tonic current: U_post = 20 mV/(1 + 3·U_pre/20 mV), 5 mV at
    full activation (the designed factor 1/4), 8 mV at half."""
    out, rec, V, ids, cov = gain_run(tmp_path, "SignalModulation.aproj", {}, 10000.0)
    assert cov.n_unmapped == 0
    assert "kind: ramp" in out.text
    t = rec.t
    u_pre, u_post = rec["n1"] + 60.0, rec["n2"] + 60.0
    for tt in (2500.0, 5000.0, 7500.0, 9990.0):
        k = int(round(tt / 0.2))
        expected = 20.0 / (1.0 + 3.0 * min(u_pre[k], 20.0) / 20.0)
        assert u_post[k] == pytest.approx(expected, abs=0.02), (tt, u_pre[k])
    print(
        f"signal modulation: U_pre {u_pre[-2]:.4f} mV -> U_post {u_post[-2]:.4f} mV, ratio "
        f"{u_post[-2] / 20.0:.4f} (designed 0.25)"
    )
    assert u_post[-2] / 20.0 == pytest.approx(0.25, abs=2e-3)
    # the traces agree with AnimatLab's update over the whole ramp
    assert np.max(np.abs(rec["n2"][1:] - V[ids["2"]])) < 1e-5
    assert t[-1] == pytest.approx(10000.0)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_file_runs_as_animatlab_updates_it(tmp_path, path):
    """1 s of every file, compiled from its import, against the numpy transcription run on the
    parsed file (stimuli that are not imported left out of both): with the model the importer
    writes (AnimatLab's update with the file's decimal values) to rounding; without bursting neurons also with
    AnimatLab's own single-precision update."""
    proj = read_project(path)
    outs, cov = map_project(proj)
    unmapped = {u.element.id for u in cov.unmapped.get("stimulus", [])}
    proj.stimuli = [s for s in proj.stimuli if s.id not in unmapped]
    out = outs[0]
    net = tmp_path / "net.yaml"
    net.write_text(out.text)
    rec = sns.Simulator(sns.compile_file(net)).run(1000.0, record=list(out.neuron_names.values()))
    names = out.neuron_names
    t, V = ref.run(proj, out.module, 1.0, single=False)
    assert max(float(np.max(np.abs(rec[names[i]][1:] - v))) for i, v in V.items() if i in names) < 1e-9
    if not any(n.gmax_ca > 0 for n in out.module.neurons):
        t, V = ref.run(proj, out.module, 1.0)
        assert max(float(np.max(np.abs(rec[names[i]][1:] - v))) for i, v in V.items() if i in names) < 1e-5


def test_coverage_of_the_public_files():
    """What the real files do not import, by kind."""
    cov = {p.name: import_file(p).coverage for p in FILES}
    leg = cov["Whole_leg_sim_Standalone.asim"]
    assert len(leg.unmapped["muscle"]) == 12 and len(leg.unmapped["stretch receptor"]) == 12
    assert len(leg.unmapped["adapter"]) == 6
    servo = cov["SimpleServo_Standalone.asim"]
    assert [u.element.name for u in servo.unmapped["chart column"]] == ["Joint_1 Angle"]
    assert len(servo.unmapped["adapter"]) == 3
    math = cov["ICanDoMath.aproj"]
    assert {u.element.name for u in math.unmapped["neuron"]} == {"Sin", "Dec", "Mid", "Low"}
    for name in (
        "SimpleCPG_Standalone.asim",
        "simpleCPG_20180205_Standalone.asim",
        "SimpleCPG.aproj",
        "SimpleMath.aproj",
        "SignalModulation.aproj",
    ):
        assert cov[name].n_unmapped == 0, name
