"""Fidelity of the default closed-loop settings against a fine-step reference.

Default: physics 0.5 ms (two PyBullet substeps), neural 0.1 ms, 30 solver iterations
(bodies/simroach2/simroach2.yaml). Reference: physics 0.1 ms (one substep), neural 0.05 ms,
50 iterations: the loop as it was before the defaults changed.

The scripted tripod (sns_compiler.body.scripted_gait: ThC1 ±0.2 rad, CTr levation 0.35 rad, the
tuned PI controllers, feet stuck in stance) at 6 and 10 Hz, 5 s, compared over t ≥ 1 s.
Measured (default vs reference):

| | 6 Hz | 10 Hz |
|---|---|---|
| thorax height (mean) | 0.898 vs 0.894 cm (0.5 %) | 0.910 vs 0.929 cm (2.1 %) |
| largest roll | 4.0 vs 3.3° | 1.8 vs 1.5° |
| pitch range | −11.1…−2.4 vs −9.8…−4.1° | −8.5…−3.5 vs −7.5…−4.7° |
| forward distance, 4 s | 2.63 vs 4.36 cm (60 %) | 4.60 vs 7.17 cm (64 %) |

Tolerances, set from these: height 3 %, largest |roll| 1.5°, pitch extremes 2.5°, distance
50–150 % of the reference. The distance is the weak point of a 0.5 ms step: with one engine
substep it falls to 0.2–7 % of the reference, with 10 solver iterations (at two substeps) to
29 % at 6 Hz; hence the defaults' two substeps and 30 iterations (docs/closed-loop.md,
"Fidelity").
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
    assert new["height"] == pytest.approx(ref["height"], rel=0.03)
    assert abs(new["roll"] - ref["roll"]) < 1.5
    assert abs(new["pitch_min"] - ref["pitch_min"]) < 2.5
    assert abs(new["pitch_max"] - ref["pitch_max"]) < 2.5


@pytest.mark.parametrize("freq", [6.0, 10.0])
def test_distance_within_half_of_the_reference(gaits, freq):
    new, ref = gaits[freq]
    assert ref["distance"] > 1.0  # the reference gait does move the body forward
    assert 0.5 * ref["distance"] < new["distance"] < 1.5 * ref["distance"]


def test_passive_stand_height_within_1_percent(mapping):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from body import _NoSim

    heights = []
    for mp in (mapping, reference(mapping)):
        res = run_closed_loop(None, mp, 2000.0, simulator=_NoSim(mp), stick_at_start=True, progress=False)
        heights.append(float(res.data["base_pos"][-1, 2]))
    assert heights[0] == pytest.approx(heights[1], rel=0.01)
