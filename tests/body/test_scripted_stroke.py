"""The scripted tripod's straight stroke (sns_compiler.body.scripted_gait, ``stride``/``drop``).

``stroke_angles`` solves, per leg, the joint angles that put the tarsus ``stride``/2 ahead of
and behind its rest position along the body axis with the thorax ``drop`` cm lower; these tests
check the solution by forward kinematics (the URDF model), the pure-ThC1 geometry it replaces,
the stimuli the gait writes from it, and (slow) the closed-loop walk it gives.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from sns_compiler.body.mapping import load_mapping
from sns_compiler.body.scripted_gait import TRIPOD, stroke_angles, tripod_network

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def _foot(mapping, leg, q):
    return mapping.model.point(f"{leg}_tarsus", q=q)


CENTRES = {"1": -0.15, "2": 0.0, "3": 0.15}  # cm: the walking network's (make_gains.py)


@pytest.mark.parametrize("stride, drop, centred", [(0.5, 0.2, False), (0.5, 0.3, False), (1.0, 0.0, True),
                                                    (1.0, 0.3, True)])
def test_stroke_ends_lie_straight_ahead_and_behind_at_the_drop(mapping, stride, drop, centred):
    """Forward kinematics of the solved angles: the tarsus at rest + (c ± stride/2, 0, drop) cm
    in the body frame (the thorax drop cm lower) within 0.01 cm, every joint within its limits
    (c = 0, or the walking network's centres for a 1 cm stride, which front and hind legs cannot
    reach centred)."""
    for leg in LEGS:
        c = CENTRES[leg[1]] if centred else 0.0
        s = stroke_angles(mapping, leg, stride, c, drop)
        assert set(s) == {j for j in mapping.joints if j.startswith(leg + "_")}
        p0 = _foot(mapping, leg, None)
        for end, sign in ((0, 1.0), (1, -1.0)):
            q = {j: v[end] for j, v in s.items()}
            want = p0 + np.array([c + sign * stride / 2, 0.0, drop])
            assert np.linalg.norm(_foot(mapping, leg, q) - want) < 0.01, (leg, end)
            for j, x in q.items():
                J = mapping.model.joints[j]
                assert J.lower - 1e-12 <= x <= J.upper + 1e-12, j


def test_a_zero_stroke_at_the_rest_height_is_the_rest_posture(mapping):
    """stride 0, drop 0: the target is the rest foot position, reached exactly by q = 0."""
    for leg in LEGS:
        for aep, pep in stroke_angles(mapping, leg, 0.0).values():
            assert aep == pytest.approx(0.0, abs=1e-6) and pep == pytest.approx(0.0, abs=1e-6)


def test_centre_shifts_the_stroke(mapping):
    """centre c: the ends at rest + (c ± stride/2, 0, drop)."""
    s = stroke_angles(mapping, "L2", 0.5, centre=0.1, drop=0.2)
    p0 = _foot(mapping, "L2", None)
    aep = _foot(mapping, "L2", {j: v[0] for j, v in s.items()})
    assert np.linalg.norm(aep - (p0 + np.array([0.35, 0.0, 0.2]))) < 0.01


def test_out_of_reach_stroke_is_refused(mapping):
    with pytest.raises(ValueError, match="out of reach"):
        stroke_angles(mapping, "L3", 6.0)


def test_pure_thc1_sweep_moves_the_feet_along_arcs(mapping):
    """ThC1 alone at ±0.2 rad (the default scripted gait): the hind tarsus moves about as far
    sideways (outwards) as forward, the front tarsus sideways (inwards) as much as forward, the
    middle one mostly forward; the three legs of a tripod cannot all follow their arcs while
    stuck to the ground (measured: hind 0.61 cm forward / 0.73 cm outwards, middle 0.54 / 0.05,
    front 0.22 / 0.26 inwards)."""
    d = {}
    for leg in LEGS:
        ahead = _foot(mapping, leg, {f"{leg}_ThC1": 0.2})
        behind = _foot(mapping, leg, {f"{leg}_ThC1": -0.2})
        side = 1.0 if leg[0] == "L" else -1.0  # outwards: +y on the left, -y on the right
        dx, dy = ahead[0] - behind[0], side * (ahead[1] - behind[1])
        assert abs(ahead[2] - behind[2]) < 1e-9  # ThC1 is a vertical axis at rest
        d[leg] = (dx, dy)
    for s in "LR":
        hx, hy = d[s + "3"]
        mx, my = d[s + "2"]
        fx, fy = d[s + "1"]
        assert 0.5 < hx < 0.7 and 0.6 < hy < 0.85  # hind: forward and outwards
        assert 0.45 < mx < 0.65 and abs(my) < 0.1  # middle: forward
        assert 0.15 < fx < 0.3 and -0.35 < fy < -0.2  # front: forward and inwards
    # the straight stroke of the same legs has no sideways component (within 0.01 cm)
    s = stroke_angles(mapping, "L3", 0.5, 0.0, 0.2)
    a = _foot(mapping, "L3", {j: v[0] for j, v in s.items()})
    b = _foot(mapping, "L3", {j: v[1] for j, v in s.items()})
    assert abs(a[1] - b[1]) < 0.02 and a[0] - b[0] == pytest.approx(0.5, abs=0.02)


def test_stroke_gait_drives_every_joint_between_its_stroke_angles(mapping):
    """With ``stride``, each joint's command input is offset + amplitude·sin(2πft + φ) with
    offset A·(AEP + PEP)/2 and amplitude A·(AEP − PEP)/2 (A = 20 nA/(θmax − θmin), the sensor's
    gain), φ = tripod phase + π/2 (the AEP at stance start); CTr adds the lift sine."""
    net = yaml.safe_load(tripod_network(mapping, 10.0, lift=0.35, stride=0.5, drop=0.2))
    stim = {s["input"]: s for s in net["stimuli"]}
    targets = {k: v["targets"] for k, v in net["inputs"].items()}
    lift_sines = [s for s in net["stimuli"] if s["input"].startswith("cmd_") and s["input"].endswith("_CTr")]
    for leg in LEGS:
        strokes = stroke_angles(mapping, leg, 0.5, 0.0, 0.2)
        for j, (aep, pep) in strokes.items():
            J = mapping.model.joints[j]
            A = 20.0 / (J.upper - J.lower)
            first = next(s for s in net["stimuli"] if s["input"] == f"cmd_{j}")
            mid, half = A * (aep + pep) / 2, A * (aep - pep) / 2
            assert float(first["offset"].split()[0]) == pytest.approx(mid, rel=1e-9, abs=1e-9)
            assert float(first["amplitude"].split()[0]) == pytest.approx(half, rel=1e-9, abs=1e-9)
            assert first["phase"] == pytest.approx(TRIPOD[leg] * 2 * math.pi + math.pi / 2)
            assert targets[f"cmd_{j}"] == [f"leg_{leg}.{j.split('_', 1)[1].lower()}_cp"]
        ctr = [s for s in lift_sines if s["input"] == f"cmd_{leg}_CTr"]
        assert len(ctr) == 2  # the stroke and the lift on the same channel
        A = 20.0 / (mapping.model.joints[f"{leg}_CTr"].upper - mapping.model.joints[f"{leg}_CTr"].lower)
        assert float(ctr[1]["amplitude"].split()[0]) == pytest.approx(-A * 0.35)
        assert stim[f"stance_{leg}"]["kind"] == "pulse"


def test_default_gait_moves_thc1_only(mapping):
    """Without ``stride``: ThC1 (±amplitude about 0 rad: A·0.2 = 2 nA, no offset) and CTr (lift)
    only, as before."""
    net = yaml.safe_load(tripod_network(mapping, 6.0, amplitude=0.2, lift=0.35))
    cmds = {s["input"] for s in net["stimuli"] if s["input"].startswith("cmd_")}
    assert cmds == {f"cmd_{leg}_{j}" for leg in LEGS for j in ("ThC1", "CTr")}
    thc1 = [s for s in net["stimuli"] if s["input"].endswith("_ThC1")]
    assert all(s["offset"] == "0 nA" and s["amplitude"] == "2 nA" for s in thc1)  # A = 10 nA/rad
    assert all("offset" not in s for s in net["stimuli"] if not s["input"].endswith("_ThC1"))


@pytest.mark.slow
def test_straight_stroke_at_the_walking_height_walks(mapping, tmp_path):
    """10 Hz, stride 0.5 cm, solved 0.2 cm below the rest height: 5 s without a flip and at
    least 20 cm forward over t >= 1 s (measured 31.3 cm, 7.8 cm/s; the pure-ThC1 stroke at
    10 Hz: 4.6 cm)."""
    import sns_compiler as sns
    from sns_compiler.body.closed_loop import run_closed_loop

    f = tmp_path / "stroke.yaml"
    f.write_text(tripod_network(mapping, 10.0, lift=0.35, duration_ms=5000.0, stride=0.5, drop=0.2))
    res = run_closed_loop(sns.compile_file(f), mapping, 5000.0, stick_at_start=True, progress=False)
    assert res.failure is None and res.sim_time == pytest.approx(5.0)
    t, pos = res.data["t"], res.data["base_pos"]
    w = t >= 1.0
    assert pos[w][-1, 0] - pos[w][0, 0] >= 20.0
