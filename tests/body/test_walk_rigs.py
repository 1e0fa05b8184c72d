"""Rig 2 of the walk: six legs stepping with the thorax supported (docs/walking.md).

Between "one leg stepping, thorax held" (tests/body/test_walk.py, rig 1: thorax 3 cm up, feet in
the air) and free walking: the same walking network on the body with the thorax held fixed at
its walking height (0.95 cm: the rest height 1.2 cm less the 0.25 cm the strokes and the height
control are designed for), feet on the ground, 2.5 s. The rig takes the body's balance out of
the loop and leaves the nervous system's coordination: what switches each leg's phase (its PEP
detector, its stance time-out, the inter-leg influences; its AEP detector or the latch's own
inactivation) and the relative phases of the legs.

Two floors: the model's own (feet stuck in loaded stance, friction 1), where a stance leg
cannot move its foot against the held thorax, so its stroke (and its PEP) is out of reach; and
a slippery floor (no stick, no friction: the preparations of insects walking on a slippery
surface, e.g. Gruhn, Zehl & Büschges 2009), where a stance foot slides and the stroke can run.
Figures are printed (run with ``-s``); the tripod, which neither floor reaches, is a strict xfail.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.body.closed_loop import run_closed_loop
from sns_compiler.body.gait import TRIPODS, phase_distance, relative_phase
from sns_compiler.body.mapping import load_mapping

ROOT = Path(__file__).resolve().parents[2]
NET = ROOT / "networks" / "simroach2" / "simroach2.yaml"
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
WALK_HEIGHT = 0.95  # cm, the thorax frame above the ground
DURATION = 2500.0  # ms
T0 = 0.5  # s: the walk command comes at 0.3 s
pytestmark = pytest.mark.slow


def _floor(mp, floor: str):
    if floor == "stick":
        return mp
    feet = [dataclasses.replace(f, stick_above=1e9) for f in mp.feet]  # never sticks
    return dataclasses.replace(mp, friction=0.0, feet=feet)


@pytest.fixture(scope="module")
def net():
    return sns.compile_file(NET)


@pytest.fixture(scope="module", params=["stick", "slippery"])
def rig(request, net):
    """(floor, figures) of one supported-thorax run: per leg the swing and stance onsets (s,
    t >= T0, from the leg's phase latch) and what triggered each switch."""
    mp = _floor(load_mapping(MAPPING), request.param)
    names = ("phase.cpg.left", "pep.out", "aep.out", "phase.timeout")
    rec = [f"leg_{leg}.{n}" for leg in LEGS for n in names]
    res = run_closed_loop(net, mp, DURATION, progress=False, fixed_base=True, base_height=WALK_HEIGHT,
                          record=rec)
    assert res.failure is None
    r = res.recording
    t = np.asarray(r.t) / 1000.0
    w = t >= T0
    out = {}
    for leg in LEGS:
        swing = (r[f"leg_{leg}.phase.cpg.left"][w] + 60.0) > 10.0
        d = np.diff(swing.astype(np.int8))
        ups, downs = np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1
        pep = r[f"leg_{leg}.pep.out"][w] + 60.0
        aep = r[f"leg_{leg}.aep.out"][w] + 60.0
        timeout = r[f"leg_{leg}.phase.timeout"][w] + 60.0
        before = lambda i: max(i - 2, 0)  # noqa: E731  (2 ms before the switch)
        by = {"PEP": int(sum(pep[before(i)] > 0.1 for i in ups)),
              "time-out": int(sum(pep[before(i)] <= 0.1 and timeout[before(i)] > 16.0 for i in ups))}
        by["influences"] = len(ups) - by["PEP"] - by["time-out"]
        out[leg] = {"swing_on": t[w][ups], "stance_on": t[w][downs], "by": by,
                    "aep": int(sum(aep[before(i)] > 0.1 for i in downs)),
                    "duty": float((~swing).mean())}
    ref = out["L1"]["stance_on"]
    for leg in LEGS:
        s = out[leg]["stance_on"]
        out[leg]["freq"] = (len(s) - 1) / (s[-1] - s[0]) if len(s) > 1 else 0.0
        out[leg]["phase"] = relative_phase(ref, s)
    err = max(phase_distance(out[leg]["phase"], 0.0 if leg in TRIPODS[0] else 0.5) for leg in LEGS)
    print(f"\n  supported thorax at {WALK_HEIGHT} cm, {request.param} floor, t >= {T0} s "
          f"(tripod error {err:.2f}):")
    for leg in LEGS:
        o = out[leg]
        print(f"  {leg}: {o['freq']:.2f} Hz, duty {o['duty']:.2f}, phase vs L1 {o['phase']:.2f}; "
              f"{len(o['swing_on'])} swings ({o['by']}), {len(o['stance_on'])} stances "
              f"({o['aep']} at the AEP)")
    return request.param, out


def test_every_leg_steps_with_the_thorax_supported(rig):
    """Every leg switches to swing and back to stance at least three times in 2 s."""
    _, out = rig
    for leg in LEGS:
        assert len(out[leg]["swing_on"]) >= 3 and len(out[leg]["stance_on"]) >= 3, leg
        assert 0.2 < out[leg]["duty"] < 0.95, leg


@pytest.mark.xfail(strict=True, reason="with the thorax supported the legs do not keep a tripod: "
                   "tripod error 0.41 on the sticky floor (legs at 4.1-8.3 Hz, not at one rate; the "
                   "middle legs' stances end by the time-out) and 0.26 on the slippery one (every leg at "
                   "8.56 Hz, each segment's pair in antiphase, neighbours on a side 0.3-0.4 cycles "
                   "apart, not 0.5) (docs/walking.md)")
def test_tripod_phases_with_the_thorax_supported(rig):
    """The tripods {L1, R2, L3} and {R1, L2, R3} at phase 0 and 0.5 of L1, within 0.1 cycles."""
    _, out = rig
    err = max(phase_distance(out[leg]["phase"], 0.0 if leg in TRIPODS[0] else 0.5) for leg in LEGS)
    assert err <= 0.1
