"""Fidelity of the default closed-loop settings against a fine-step reference.

Default: the mapping's (bodies/simroach2/simroach2.yaml): MuJoCo, physics 0.5 ms (one engine
step), neural 0.1 ms, at most 30 solver iterations, MuJoCo's implicit joint damping, foot
constraints of impedance 0.99. Reference: the same body and engine settings at physics 0.1 ms,
neural 0.05 ms, 50 iterations.

The scripted tripod (sns_compiler.body.scripted_gait: ThC1 ±0.2 rad, CTr levation 0.35 rad, the
tuned PI controllers, feet stuck in stance) at 6 and 10 Hz, 5 s, compared over t ≥ 1 s.
Measured (default vs reference, 2026-12-24):

| | 6 Hz | 10 Hz |
|---|---|---|
| thorax height (mean) | 0.926 vs 0.932 cm (0.7 %) | 0.950 vs 0.957 cm (0.7 %) |
| largest roll | 4.12 vs 3.94° | 1.82 vs 1.48° |
| pitch range | −9.50…−3.58 vs −9.88…−3.41° | −6.72…−4.48 vs −6.83…−4.31° |
| forward distance, 4 s | 5.90 vs 5.99 cm (98 %) | 7.33 vs 7.80 cm (94 %) |

Tolerances, set from these: height 2 %, largest |roll| 1°, pitch extremes 1°, distance 85-115 %
of the reference. (PyBullet, the defaults until 2026-12-24, at two 0.25 ms substeps and 30
iterations reached only 60-64 % of its reference's distance, with tolerances of 3 %, 1.5°, 2.5°
and 50-150 %; docs/closed-loop.md, "Fidelity".) The passive stand: 1.0834 cm at both steps.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.closed_loop import run_closed_loop
from sns_compiler.body.mapping import load_mapping
from sns_compiler.body.scripted_gait import tripod_network

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def reference(mp):
    return dataclasses.replace(mp, dt_physics_ms=0.1, dt_neural=0.05, substeps=2, solver_iterations=50,
                               engine_substeps=1)


def _gait(mp, freq, tmp):
    import pybullet as pb

    import sns_compiler as sns

    f = tmp / f"tripod_{freq:g}.yaml"
    f.write_text(tripod_network(mp, freq, amplitude=0.2, lift=0.35, duration_ms=5000.0))
    res = run_closed_loop(sns.compile_file(f), mp, 5000.0, stick_at_start=True, progress=False)
    d = res.data
    sel = d["t"] >= 1.0
    pos = d["base_pos"][sel]
    eul = np.degrees([pb.getEulerFromQuaternion(o) for o in d["base_orn"][sel]])
    return {"failure": res.failure, "t_end": float(d["t"][-1]), "height": float(pos[:, 2].mean()),
            "roll": float(np.abs(eul[:, 0]).max()), "pitch_min": float(eul[:, 1].min()),
            "pitch_max": float(eul[:, 1].max()), "distance": float(pos[-1, 0] - pos[0, 0])}


def _gait_job(job: tuple[float, bool, str]) -> dict:
    """One gait of the fixture in a worker process: (frequency, reference?, tmp dir)."""
    freq, ref, tmp = job
    mp = load_mapping(MAPPING)
    return _gait(reference(mp) if ref else mp, freq, Path(tmp) / ("ref" if ref else "default"))


@pytest.fixture(scope="module")
def gaits(tmp_path_factory):
    from concurrent.futures import ProcessPoolExecutor

    tmp = tmp_path_factory.mktemp("fidelity")
    for sub in ("ref", "default"):
        (tmp / sub).mkdir()
    jobs = [(freq, ref, str(tmp)) for freq in (6.0, 10.0) for ref in (False, True)]
    with ProcessPoolExecutor(max_workers=2) as pool:  # four independent runs, two cores
        res = dict(zip(jobs, pool.map(_gait_job, jobs), strict=True))
    out = {}
    for freq in (6.0, 10.0):
        out[freq] = (res[freq, False, str(tmp)], res[freq, True, str(tmp)])
        print(f"\n{freq:g} Hz default  {out[freq][0]}\n{freq:g} Hz reference {out[freq][1]}", file=sys.stderr)
    return out


@pytest.mark.parametrize("freq", [6.0, 10.0])
def test_scripted_tripod_runs_5_s_without_a_flip(gaits, freq):
    new, ref = gaits[freq]
    assert new["failure"] is None and ref["failure"] is None
    assert new["t_end"] == pytest.approx(5.0)


@pytest.mark.parametrize("freq", [6.0, 10.0])
def test_height_roll_pitch_match_the_reference(gaits, freq):
    new, ref = gaits[freq]
    assert new["height"] == pytest.approx(ref["height"], rel=0.02)
    assert abs(new["roll"] - ref["roll"]) < 1.0
    assert abs(new["pitch_min"] - ref["pitch_min"]) < 1.0
    assert abs(new["pitch_max"] - ref["pitch_max"]) < 1.0


@pytest.mark.parametrize("freq", [6.0, 10.0])
def test_distance_within_15_percent_of_the_reference(gaits, freq):
    new, ref = gaits[freq]
    assert ref["distance"] > 1.0  # the reference gait does move the body forward
    assert 0.85 * ref["distance"] < new["distance"] < 1.15 * ref["distance"]


def test_passive_stand_height_within_1_percent(mapping):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from body import _NoSim

    heights = []
    for mp in (mapping, reference(mapping)):
        res = run_closed_loop(None, mp, 2000.0, simulator=_NoSim(mp), stick_at_start=True, progress=False)
        heights.append(float(res.data["base_pos"][-1, 2]))
    assert heights[0] == pytest.approx(heights[1], rel=0.01)
