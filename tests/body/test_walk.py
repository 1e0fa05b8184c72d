"""SimRoach2 walking closed loop: rigs and the paper's acceptance figures.

What holds today is asserted; the acceptance figures the walk does not reach yet are strict
xfails (they fail loudly, as XPASS, the day the walk reaches them): see docs/walking.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.body.closed_loop import run_closed_loop
from sns_compiler.body.gait import TRIPODS, onsets, phase_distance, summarize
from sns_compiler.body.mapping import load_mapping

ROOT = Path(__file__).resolve().parents[2]
NET = ROOT / "networks" / "simroach2" / "simroach2.yaml"
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


@pytest.fixture(scope="module")
def net():
    return sns.compile_file(NET)


@pytest.fixture(scope="module")
def walk(mapping, net):
    return run_closed_loop(net, mapping, 5000.0, progress=False)


def test_legs_step_in_the_air_with_the_thorax_held(mapping, net):
    """Rig 1: thorax held 3 cm up, feet free: every leg cycles between its swing and stance
    targets (the IK postures of generated/gains.yaml), switched by its own AEP and PEP detectors
    (or the stance time-out)."""
    from sns_compiler.yamlio import load_yaml

    gains = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]
    res = run_closed_loop(net, mapping, 1500.0, progress=False, fixed_base=True, base_height=3.0)
    t, q = res.data["t"], res.data["q"]
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        j = mapping.joints.index(f"{leg}_ThC1")
        x = q[t > 0.5, j]
        stroke = float(gains[f"{leg}_ThC1_aep"]) - float(gains[f"{leg}_ThC1_pep"])
        assert np.ptp(x) > 0.5 * stroke, leg  # more than half the designed AEP-PEP stroke
        ups = np.flatnonzero(np.diff(np.sign(x - x.mean())) > 0)
        assert len(ups) >= 2, leg  # at least two steps in one second (hind legs: 2)


def test_free_walk_5_s_steps_forward_without_a_flip(walk, mapping):
    """Rig 3: free walking from a stand (walk command at 0.3 s) for 5 s: no flip, forward,
    every leg stepping (measured: 8.4 cm over 4 s, lateral drift 1.2 cm, 3.1-4.6 Hz, duty
    0.39-0.54, roll -11.1..10.0°)."""
    assert walk.failure is None and walk.sim_time == pytest.approx(5.0)
    feet = [f.name for f in mapping.feet]
    g = summarize(walk.data, feet, t0=1.0)
    assert g.distance > 3.0  # forward
    assert abs(g.lateral_drift) < 0.2 * g.distance
    assert all(f > 2.0 for f in g.frequency.values())  # every leg steps, > 2 Hz
    assert all(0.3 < d < 0.7 for d in g.duty.values())
    assert -15 < g.roll[0] and g.roll[1] < 15


def test_tripods_alternate_across_segments(walk, mapping):
    """Within each segment the left and right legs step in antiphase, within 0.2 cycles
    (measured: 0.40, 0.34, 0.50 for the front, middle and hind segments)."""
    feet = [f.name for f in mapping.feet]
    t, stuck = walk.data["t"], walk.data["stuck"]
    w = t >= 1.0
    ons = {f: onsets(t[w], stuck[w, i]) for i, f in enumerate(feet)}
    from sns_compiler.body.gait import relative_phase

    for seg in "123":
        p = relative_phase(ons["L" + seg], ons["R" + seg])
        assert phase_distance(p, 0.5) < 0.2, (seg, p)


@pytest.mark.xfail(strict=True, reason="steady speed 2.1 cm/s, not 18-22 cm/s (docs/walking.md)")
def test_acceptance_speed(walk, mapping):
    g = summarize(walk.data, [f.name for f in mapping.feet], t0=1.0)
    assert 18.0 <= g.speed <= 22.0


@pytest.mark.xfail(strict=True, reason="tripod error 0.48 cycles, not within 0.1 (docs/walking.md)")
def test_acceptance_tripod(walk, mapping):
    g = summarize(walk.data, [f.name for f in mapping.feet], t0=1.0)
    assert g.tripod_error <= 0.1
    assert set(TRIPODS[0]) | set(TRIPODS[1]) == set(g.phase)


@pytest.mark.xfail(strict=True, reason="pitch -17.7..3.4 deg, roll -11.1..10.0 deg: not within ±6 / "
                   "±7 deg (docs/walking.md)")
def test_acceptance_attitude(walk, mapping):
    g = summarize(walk.data, [f.name for f in mapping.feet], t0=1.0)
    assert -6 <= g.pitch[0] and g.pitch[1] <= 6 and -7 <= g.roll[0] and g.roll[1] <= 7


HOLD = (2000.0, 200.0)  # L2 held in stance from 2.0 s for 200 ms


@pytest.fixture(scope="module")
def held_walk(mapping, net):
    """The default walk with L2 held in stance for 200 ms mid-walk (input hold_stance_L2 drives
    its AEP detector)."""
    stim = list(net.meta["stimuli"]) + [
        {"input": "hold_stance_L2", "kind": "pulse", "start": HOLD[0], "width": HOLD[1], "value": 20.0}
    ]
    return run_closed_loop(net, mapping, 5000.0, progress=False, stimuli=stim)


@pytest.fixture(scope="module")
def in_phase_walk(mapping, net):
    """The walk started with every leg swinging at once (seed_swing_all for seed_swing)."""
    stim = [s if s["input"] != "seed_swing" else dict(s, input="seed_swing_all") for s in net.meta["stimuli"]]
    return run_closed_loop(net, mapping, 5000.0, progress=False, stimuli=stim)


def _three_steps_after(data, feet, t_from: float) -> float:
    """The time of the third stance onset of L1 after ``t_from`` (s)."""
    t = data["t"]
    ons = onsets(t, data["stuck"][:, feet.index("L1")])
    later = ons[ons > t_from]
    assert len(later) >= 4, later
    return float(later[2])


def test_a_leg_held_in_stance_stays_stuck_and_the_walk_goes_on(held_walk, mapping):
    """The re-coordination rig: L2's foot stays stuck for the whole hold, the body does not flip
    and every leg steps again afterwards."""
    feet = [f.name for f in mapping.feet]
    t, stuck = held_walk.data["t"], held_walk.data["stuck"]
    w = (t >= (HOLD[0] + 20.0) / 1000.0) & (t <= (HOLD[0] + HOLD[1]) / 1000.0)
    assert stuck[w, feet.index("L2")].all()
    assert held_walk.failure is None and held_walk.sim_time == pytest.approx(5.0)
    g = summarize(held_walk.data, feet, t0=(HOLD[0] + HOLD[1]) / 1000.0 + 0.3)
    assert all(f > 2.0 for f in g.frequency.values())


@pytest.mark.xfail(strict=True, reason="tripod error 0.25 cycles from three steps after the 200 ms "
                   "hold (t >= 2.65 s), not within 0.1 (docs/walking.md)")
def test_acceptance_recoordination_after_a_held_leg(held_walk, mapping):
    feet = [f.name for f in mapping.feet]
    t0 = _three_steps_after(held_walk.data, feet, (HOLD[0] + HOLD[1]) / 1000.0)
    g = summarize(held_walk.data, feet, t0=t0)
    assert g.tripod_error <= 0.1


@pytest.mark.xfail(strict=True, reason="started with all legs in one phase the body rolls over at "
                   "2.77 s (docs/walking.md)")
def test_acceptance_recoordination_from_all_legs_in_phase(in_phase_walk, mapping):
    feet = [f.name for f in mapping.feet]
    assert in_phase_walk.failure is None
    t0 = _three_steps_after(in_phase_walk.data, feet, 0.35)
    g = summarize(in_phase_walk.data, feet, t0=t0)
    assert g.tripod_error <= 0.1


# ---- height control (paper §2.4.4; docs/walking.md) -------------------------------------------

DESIRED_HEIGHT = 0.95  # cm: the thorax frame at the rest height 1.2 cm less make_gains.HEIGHT_DROP
STANCE_GAINS = (0.26, 0.28, 0.30, 0.32, 0.34, 0.36)  # the walk is chaotic: judged over six walks


@pytest.fixture(scope="module")
def height_walks(mapping):
    """(height_control, stance_gain) -> the 5 s walk."""
    return {(on, sg): run_closed_loop(sns.compile_file(NET, {"height_control": on, "stance_gain": sg}),
                                      mapping, 5000.0, progress=False)
            for on in (1, 0) for sg in STANCE_GAINS}


def _height_rms(res, mapping) -> float:
    """RMS distance (cm) of the thorax frame's height from DESIRED_HEIGHT over t >= 1 s (up to
    0.3 s before a failure)."""
    from sns_compiler.body.walk import thorax_height

    t = res.data["t"]
    w = (t >= 1.0) & (t <= (t[-1] - 0.3 if res.failure else t[-1]))
    if w.sum() < 100:
        return float("nan")
    h = thorax_height(res.data, mapping)[w]
    return float(np.sqrt(np.mean((h - DESIRED_HEIGHT) ** 2)))


def test_height_control_brings_the_thorax_closer_to_its_desired_height(height_walks, mapping):
    """Over the six walks at stance_gain 0.26-0.36, the thorax height's RMS distance from the
    desired 0.95 cm is smaller with height control on than off (mean over the walks that last
    past 1.3 s); the figures are printed."""
    rms = {k: _height_rms(r, mapping) for k, r in height_walks.items()}
    print("\n  thorax height RMS from 0.95 cm (outcome), per stance_gain:")
    for sg in STANCE_GAINS:
        cells = []
        for on in (1, 0):
            r = height_walks[on, sg]
            cells.append(f"{'on' if on else 'off'} {rms[on, sg]:.3f} ({'flip/fall' if r.failure else '5 s'} "
                         f"{r.sim_time:.2f} s)")
        print(f"  {sg:.2f}: " + ", ".join(cells))
    mean = {on: float(np.nanmean([rms[on, sg] for sg in STANCE_GAINS])) for on in (1, 0)}
    fails = {on: sum(height_walks[on, sg].failure is not None for sg in STANCE_GAINS) for on in (1, 0)}
    print(f"  mean: on {mean[1]:.3f} cm ({fails[1]} of 6 fail), off {mean[0]:.3f} cm ({fails[0]} of 6 fail)")
    assert mean[1] < mean[0]
