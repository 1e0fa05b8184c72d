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


def _rig1(mapping, net):
    """Rig 1, 1.5 s: per leg, ThC1's travel over t > 0.5 s as a fraction of the designed AEP-PEP
    stroke (the IK postures of generated/gains.yaml) and its count of upward mean crossings."""
    from sns_compiler.yamlio import load_yaml

    gains = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]
    res = run_closed_loop(net, mapping, 1500.0, progress=False, fixed_base=True, base_height=3.0)
    t, q = res.data["t"], res.data["q"]
    out = {}
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        j = mapping.joints.index(f"{leg}_ThC1")
        x = q[t > 0.5, j]
        stroke = float(gains[f"{leg}_ThC1_aep"]) - float(gains[f"{leg}_ThC1_pep"])
        ups = np.flatnonzero(np.diff(np.sign(x - x.mean())) > 0)
        out[leg] = (float(np.ptp(x)) / stroke, len(ups))
    print("\n  rig 1 (ThC1 travel / stroke, steps):", {k: (round(a, 2), n) for k, (a, n) in out.items()})
    return out


@pytest.fixture(scope="module")
def rig1(mapping, net):
    return _rig1(mapping, net)


def test_legs_step_in_the_air_with_the_thorax_held(rig1):
    """Rig 1: thorax held 3 cm up, feet free: every leg cycles between its swing and stance
    targets, switched by its own AEP and PEP detectors (or the stance time-out): measured 8-9
    steps in the second and 0.70-1.41 of the designed stroke (front legs 0.70, 0.71); asserted:
    at least five steps and more than half the stroke, every leg."""
    for leg, (travel, steps) in rig1.items():
        assert steps >= 5, leg
        assert travel > 0.5, leg


# The walk is chaotic: a change of the last digits anywhere (a package's new release, a stance
# gain 5e-5 away) gives another trajectory after a few seconds, and about one walk in four
# flips or sinks before 5 s. What the walk does is therefore judged over an ensemble of eight
# walks whose stance gains differ by 5e-5 (a perturbation of roundoff size for the gait), with
# margins set from the spread measured (docs/walking.md, "Results").
ENSEMBLE = tuple(round(0.9499 + 5e-5 * k, 5) for k in range(8))  # stance_gain around the default 0.95


def _walk_summary(stance_gain: float) -> dict:
    """One 5 s walk from a stand at ``stance_gain``, reduced to what the ensemble tests read (run
    in a worker process)."""
    from sns_compiler.body.gait import relative_phase

    mp = load_mapping(MAPPING)
    res = run_closed_loop(sns.compile_file(NET, {"stance_gain": str(stance_gain)}), mp, 5000.0,
                          progress=False)
    feet = [f.name for f in mp.feet]
    g = summarize(res.data, feet, t0=1.0)
    t, stuck = res.data["t"], res.data["stuck"]
    w = t >= 1.0
    ons = {f: onsets(t[w], stuck[w, i]) for i, f in enumerate(feet)}
    lr = [phase_distance(relative_phase(ons["L" + s], ons["R" + s]), 0.5) for s in "123"]
    return {"stance_gain": stance_gain, "failure": res.failure, "t_end": res.sim_time,
            "distance": g.distance, "drift": g.lateral_drift, "frequency": dict(g.frequency),
            "duty": dict(g.duty), "roll": tuple(g.roll), "pitch": tuple(g.pitch), "speed": g.speed,
            "tripod_error": g.tripod_error, "phased": sorted(g.phase), "left_right": lr}


@pytest.fixture(scope="module")
def ensemble():
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2) as pool:
        out = list(pool.map(_walk_summary, ENSEMBLE))
    print("\n  stance_gain  outcome        distance  drift  speed  tripod  pitch          roll         "
          "left-right phase (1, 2, 3)  stepping (Hz)")
    for r in out:
        outcome = "5 s" if r["failure"] is None else f"fails {r['t_end']:.2f} s"
        print(f"  {r['stance_gain']:.5f}    {outcome:13s}  {r['distance']:6.2f}  {r['drift']:+5.2f}  "
              f"{r['speed']:5.2f}  {r['tripod_error']:5.2f}  {r['pitch'][0]:+5.1f}..{r['pitch'][1]:+5.1f}  "
              f"{r['roll'][0]:+5.1f}..{r['roll'][1]:+5.1f}  " + " ".join(f"{x:.2f}" for x in r["left_right"])
              + f"           {min(r['frequency'].values()):.2f}-{max(r['frequency'].values()):.2f}")
    return out


def test_free_walk_5_s_steps_forward_without_a_flip(ensemble):
    """Rig 3: free walking from a stand (walk command at 0.3 s) for 5 s, over the ensemble.
    Measured (8 walks, MuJoCo at the mapping's settings, 2026-12-24): all 8 last 5 s and go
    20.4-22.3 cm forward over 4 s (5.10-5.57 cm/s), every leg stepping at 6.4-7.7 Hz, lateral
    drift -3.7..+4.3 cm (at most 20 % of the distance, median 12 %), roll -7.7..+7.3°. (Before
    the latch that holds and the stiff stance, networks/lib/stepping.yaml: 1.86-2.11 cm/s at
    3.6-5 Hz.) Asserted with margins: at least six walks last 5 s, and each of those walks
    forward (> 15 cm), steps with every leg (> 5 Hz, duty 0.25-0.75) and stays within ±10° of
    roll; the median drift stays below 20 % of the distance."""
    done = [r for r in ensemble if r["failure"] is None]
    assert len(done) >= 6, [(r["stance_gain"], r["failure"]) for r in ensemble]
    for r in done:
        assert r["t_end"] == pytest.approx(5.0)
        assert r["distance"] > 15.0, r
        assert all(f > 5.0 for f in r["frequency"].values()), r
        assert all(0.25 < d < 0.75 for d in r["duty"].values()), r
        assert -10 < r["roll"][0] and r["roll"][1] < 10, r
    assert np.median([abs(r["drift"]) / r["distance"] for r in done]) < 0.2


def test_tripods_alternate_across_segments(ensemble):
    """Within each segment the left and right legs step in antiphase: over the walks that last
    5 s, the median distance of each segment's left-right relative phase from 0.5 is below 0.15
    cycles (measured: 0.091, 0.006 and 0.002 for the front, middle and hind segments; 0.13, 0.14,
    0.04 before the latch that holds)."""
    done = [r for r in ensemble if r["failure"] is None]
    med = np.median([r["left_right"] for r in done], axis=0)
    print(f"\n  median left-right phase distance from 0.5: {med.round(3).tolist()}")
    assert np.all(med < 0.15), med


@pytest.mark.xfail(strict=True, reason="5.10-5.57 cm/s over the ensemble's 5 s walks (all 8 last 5 s); "
                   "not 18-22 cm/s (docs/walking.md)")
def test_acceptance_speed(ensemble):
    """Every walk of the ensemble lasts 5 s at a steady 18-22 cm/s (paper: just below 20)."""
    assert all(r["failure"] is None and 18.0 <= r["speed"] <= 22.0 for r in ensemble)


@pytest.mark.xfail(strict=True, reason="tripod error 0.077-0.142 cycles over the ensemble (5 of 8 walks "
                   "within 0.1), not within 0.1 in every walk (docs/walking.md)")
def test_acceptance_tripod(ensemble):
    """Every walk of the ensemble keeps the tripods within 0.1 cycles."""
    assert all(r["failure"] is None and r["tripod_error"] <= 0.1 for r in ensemble)
    assert all(set(r["phased"]) == set(TRIPODS[0]) | set(TRIPODS[1]) for r in ensemble)


@pytest.mark.xfail(strict=True, reason="pitch -10.3..-2.2 deg and roll -7.7..+7.3 deg over the ensemble: "
                   "not within ±6 / ±7 deg (docs/walking.md)")
def test_acceptance_attitude(ensemble):
    """Every walk of the ensemble keeps pitch within ±6° and roll within ±7°."""
    assert all(r["failure"] is None and -6 <= r["pitch"][0] and r["pitch"][1] <= 6
               and -7 <= r["roll"][0] and r["roll"][1] <= 7 for r in ensemble)


WALK_OFF = 2.0  # s: the walk command of the stand -> walk -> stand run ends here


@pytest.fixture(scope="module")
def stand_walk_stand(mapping, net):
    """Standing, the walk command from 0.3 to 2.0 s (input ``walk``), standing again to 3.5 s."""
    stim = [s if s["input"] != "walk" else
            {"input": "walk", "kind": "pulse", "start": 300.0, "width": WALK_OFF * 1e3 - 300.0, "value": 20.0}
            for s in net.meta["stimuli"]]
    return run_closed_loop(net, mapping, 3500.0, progress=False, stimuli=stim)


def test_stand_then_walk_on_command(stand_walk_stand, mapping):
    """Stand -> walk: with the command on (0.3-2.0 s) every leg steps (at least three stance
    onsets between 0.5 and 2.0 s; measured 11-12) and the body goes forward (measured 8.40 cm by
    2.0 s), without a flip up to 2.5 s."""
    r = stand_walk_stand
    t, stuck, x = r.data["t"], r.data["stuck"], r.data["base_pos"][:, 0]
    assert r.failure is None or r.sim_time > WALK_OFF + 0.5, r.failure
    for i, f in enumerate(m.name for m in mapping.feet):
        ons = onsets(t, stuck[:, i])
        assert ((ons > 0.5) & (ons < WALK_OFF)).sum() >= 3, f
    assert x[np.searchsorted(t, WALK_OFF)] - x[0] > 1.0


def test_walk_then_stand_on_command(stand_walk_stand, mapping):
    """Walk -> stand: from 0.5 s after the command ends every foot is stuck (at least 95 % of the
    time) and no leg starts a new stance after 0.3 s. Measured: every foot stuck 100 % after
    2.5 s, no stance onset after 2.3 s (the stand command lands a leg caught in swing,
    networks/lib/stepping.yaml; without it R3 swung on, stuck 0 %)."""
    r = stand_walk_stand
    assert r.failure is None
    t, stuck = r.data["t"], r.data["stuck"]
    for i in range(stuck.shape[1]):
        assert stuck[t > WALK_OFF + 0.5, i].mean() >= 0.95
        assert (onsets(t, stuck[:, i]) > WALK_OFF + 0.3).sum() == 0


HOLD = (2000.0, 200.0)  # L2 held in stance from 2.0 s for 200 ms


@pytest.fixture(scope="module")
def held_walk(mapping, net):
    """The default walk with L2 held in stance for 200 ms mid-walk (input hold_stance_L2 drives
    its AEP detector)."""
    stim = list(net.meta["stimuli"]) + [
        {"input": "hold_stance_L2", "kind": "pulse", "start": HOLD[0], "width": HOLD[1], "value": 20.0}
    ]
    # 3.5 s: 1.3 s after the hold (about five steps); the walk's own flips (one walk in four of the
    # ensemble) came at 4.2 s, and they are judged by the ensemble, not here
    return run_closed_loop(net, mapping, HELD_MS, progress=False, stimuli=stim)


HELD_MS = 3500.0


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
    """The re-coordination rig: L2's foot lands within 50 ms of the hold's start (a swing takes
    40-55 ms; measured: in swing at 2.0 s, stuck from 2.022 s) and stays stuck to the hold's end,
    the body does not flip and every leg steps again afterwards."""
    feet = [f.name for f in mapping.feet]
    t, stuck = held_walk.data["t"], held_walk.data["stuck"]
    held = stuck[:, feet.index("L2")]
    during = (t >= HOLD[0] / 1000.0) & (t <= (HOLD[0] + HOLD[1]) / 1000.0)
    landed = t[during & held][0]
    assert landed <= (HOLD[0] + 50.0) / 1000.0
    assert held[during & (t >= landed)].all()
    assert held_walk.failure is None and held_walk.sim_time == pytest.approx(HELD_MS / 1000.0)
    g = summarize(held_walk.data, feet, t0=(HOLD[0] + HOLD[1]) / 1000.0 + 0.3)
    assert all(f > 2.0 for f in g.frequency.values())


def test_acceptance_recoordination_after_a_held_leg(held_walk, mapping):
    """After L2 is held in stance for 200 ms mid-walk the gait is a tripod again within three
    steps: the tripod error from L1's third stance onset after the release on is within 0.1
    cycles (measured 0.083 from t = 2.69 s)."""
    feet = [f.name for f in mapping.feet]
    t0 = _three_steps_after(held_walk.data, feet, (HOLD[0] + HOLD[1]) / 1000.0)
    g = summarize(held_walk.data, feet, t0=t0)
    assert g.tripod_error <= 0.1


@pytest.mark.xfail(strict=True, reason="started with all legs in one phase the body walks 5 s (5.36 cm/s) "
                   "but the tripod error from three steps on (t >= 0.79 s) is 0.110 cycles, not within "
                   "0.1 (docs/walking.md)")
def test_acceptance_recoordination_from_all_legs_in_phase(in_phase_walk, mapping):
    feet = [f.name for f in mapping.feet]
    assert in_phase_walk.failure is None
    t0 = _three_steps_after(in_phase_walk.data, feet, 0.35)
    g = summarize(in_phase_walk.data, feet, t0=t0)
    assert g.tripod_error <= 0.1


# ---- height control (paper §2.4.4; docs/walking.md) -------------------------------------------

DESIRED_HEIGHT = 0.95  # cm: the thorax frame at the rest height 1.2 cm less make_gains.HEIGHT_DROP


LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def height_walk(mapping):
    """2 s of the default walk with height control on, its units' outputs recorded."""
    rec = [f"leg_{leg}.height.{n}" for leg in LEGS for n in ("err", "out")]
    return run_closed_loop(sns.compile_file(NET, {"height_control": 1}), mapping, 2000.0, progress=False,
                           record=rec)


def test_height_control_acts_in_loaded_stance_only(height_walk, mapping):
    """In the closed loop, each leg's height-control output is active (more than 1 mV above rest)
    only while its foot is stuck (stance and loaded: the stick rule and the unit's gate read the
    same stance neuron), but for the transitions (under 5 % of the unstuck time); it is active in
    the hind legs' stances (the walking thorax is lower than the desired 0.95 cm: the error is
    positive there). Whether it helps the walk is judged in docs/walking.md over six walks (it
    does not measurably: height control is off by default)."""
    rec = height_walk.recording
    names = list(rec.names)
    feet = [f.name for f in mapping.feet]
    t = height_walk.data["t"]
    stuck = height_walk.data["stuck"]
    # recording rows of the neurons and of the body are the same steps (every 1 ms)
    assert len(rec.t) == len(t)
    w = t >= 0.5
    for leg in LEGS:
        out = rec.V[:, names.index(f"leg_{leg}.height.out")] + 60.0  # U above rest (mV)
        on = out > 1.0
        free = ~stuck[:, feet.index(leg)] & w
        frac_free = float(on[free].mean()) if free.any() else 0.0
        frac_stance = float(on[stuck[:, feet.index(leg)] & w].mean())
        print(f"  {leg}: active in {frac_stance:.0%} of its stance, {frac_free:.1%} of its swing")
        assert frac_free < 0.05, leg
        if leg.endswith("3"):
            assert frac_stance > 0.1, leg
