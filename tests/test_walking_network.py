"""The SimRoach2 walking network (networks/simroach2/), unit by unit, open loop.

Each test drives the network's own inputs and the sensor currents the body would inject
(I = A·θ into a perceived-position neuron, A = G_m·R/(θmax − θmin); 1 nA per mN into a load
neuron) and checks one unit's function, so that a change to a unit is caught where it is made.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import sns_compiler as sns

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "networks" / "simroach2" / "simroach2.yaml"
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def net():
    return sns.compile_file(NET)


def _gains():
    path = ROOT / "networks" / "simroach2" / "make_gains.py"
    spec = importlib.util.spec_from_file_location("make_gains", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_gains"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_generated_gains_are_up_to_date():
    """generated/gains.yaml is what make_gains.py writes from the committed tuning and URDF."""
    mod = _gains()
    assert (ROOT / "networks" / "simroach2" / "generated" / "gains.yaml").read_text() == mod.gains_yaml()


def test_generated_strokes_are_straight_at_the_walking_height():
    """The AEP and PEP angles of generated/gains.yaml put each tarsus, by forward kinematics,
    at its rest position + (CENTRE ± STRIDE/2, 0, DROP) cm in the body frame (the stroke solved
    with the thorax DROP cm below its rest height, where the body walks) within 0.01 cm."""
    import numpy as np

    from sns_compiler.body.mapping import load_mapping
    from sns_compiler.yamlio import load_yaml

    mod = _gains()
    assert 0.0 < mod.DROP < 0.5 and mod.STRIDE == 1.0
    p = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]
    mp = load_mapping(MAPPING)
    for leg in LEGS:
        joints = [j for j in mp.joints if j.startswith(leg + "_")]
        p0 = mp.model.point(f"{leg}_tarsus")
        for end, sign in (("aep", 1.0), ("pep", -1.0)):
            q = {j: float(p[f"{j}_{end}"]) for j in joints}
            want = p0 + np.array([mod.CENTRE[leg[1]] + sign * mod.STRIDE / 2, 0.0, mod.DROP])
            assert np.linalg.norm(mp.model.point(f"{leg}_tarsus", q=q) - want) < 0.01, (leg, end)


def test_make_gains_refuses_a_stroke_out_of_reach(tmp_path, capsys):
    """A stride the legs cannot reach: exit 2, one message, nothing written."""
    mod = _gains()
    out = tmp_path / "gains.yaml"
    assert mod.main(["--stride", "6", "--out", str(out)]) == 2
    assert "out of reach" in capsys.readouterr().err and not out.exists()


def test_tuned_gains_reach_the_controllers(net):
    """The PI controller of L2_ThC1 carries the tuned k_P: its P synapse is transmission(k_P) at
    dE = 220 mV, R = 20 mV, G_m = 1 µS: g = 20·k_P/(220 − 20·k_P)."""
    from sns_compiler.yamlio import load_yaml

    data, _ = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")
    kP = float(data["params"]["L2_ThC1_kP"])
    post = net.neuron_index("leg_L2.thc1.mn_pos")
    pre = net.neuron_index("leg_L2.thc1.err_pos")
    g = [net.syn_w[0, s] for s in range(net.indptr[post], net.indptr[post + 1])
         if net.cls_pre[net.syn_cls[s]] == pre]
    assert g == [pytest.approx(20 * kP / (220 - 20 * kP))]
    # and the capacitance the tuning used (bodies/simroach2/design.yaml: 2 nF)
    assert net.nrn[0, post] == pytest.approx(2.0)


def test_names_bind_to_the_mapping(net):
    from sns_compiler.body.closed_loop import Binding
    from sns_compiler.body.mapping import load_mapping

    b = Binding(load_mapping(MAPPING), net)
    assert (b.mn >= 0).all() and len(b.mn) == 60 and (b.foot >= 0).all() and len(b.sensor) == 42


class OpenLoop:
    """The network with the body's sensor currents set by hand."""

    def __init__(self, net, stimuli):
        self.net = net
        self.sim = sns.Simulator(net, dt=0.1)
        self.sim.set_stimuli(stimuli)
        self.A = {}

    def angle(self, leg, joint, theta, lo=-1.0, hi=1.0):
        self.sim.I_ext[self.net.neuron_index(f"leg_{leg}.{joint}.pp")] = 20.0 / (hi - lo) * theta

    def load(self, leg, mN):
        self.sim.I_ext[self.net.neuron_index(f"leg_{leg}.load")] = mN

    def run(self, ms):
        self.sim.advance(int(round(ms / 0.1)))

    def U(self, name):
        i = self.net.neuron_index(name)
        return float(self.sim.V[i] + 60.0)  # every neuron of the network rests at -60 mV

    def swinging(self, leg):
        return self.U(f"leg_{leg}.phase.cpg.left") > 10 and self.U(f"leg_{leg}.phase.cpg.right") < 5


SEED = [{"input": "seed_stance", "kind": "pulse", "value": 20.0, "start": 0.0, "width": 10.0}]
WALK = [{"input": "walk", "kind": "step", "value": 20.0, "start": 50.0}]


def _pep_angle(leg):
    """ThC1's PEP and AEP detection angles (rad) of ``leg``: ``detect`` (``detect_hind`` for the
    hind legs) of the designed stroke inside its PEP and AEP, as simroach2.yaml sets them."""
    from sns_compiler.yamlio import load_yaml

    p = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]
    top = load_yaml(ROOT / "networks" / "simroach2" / "simroach2.yaml")[0]["params"]
    detect = float(top["detect"]["default"])
    if leg.endswith("3"):
        hind = top["detect_hind"]["default"]
        detect = detect if hind == "detect" else float(hind)
    aep, pep = float(p[f"{leg}_ThC1_aep"]), float(p[f"{leg}_ThC1_pep"])
    return pep + detect * (aep - pep), aep - detect * (aep - pep)


def _mid(pep, aep):
    """A stance leg's ThC1 between its detection angles, 0.02 rad on the AEP's side (with
    ``detect`` 0.5 the two angles coincide: there the AEP detector holds the stance)."""
    return 0.5 * (pep + aep) + 0.02


def test_pep_detector_starts_swing_at_theta_pep(net):
    pep, aep = _pep_angle("L2")
    ol = OpenLoop(net, SEED + WALK)
    for leg in LEGS:
        ol.angle(leg, "thc1", _mid(pep, aep))  # mid-stroke: not past the PEP
    ol.run(150)
    assert not any(ol.swinging(leg) for leg in LEGS)  # all in stance, walking, mid-stroke
    ol.angle("L2", "thc1", pep + 0.05)  # just before the PEP
    ol.run(30)
    assert not ol.swinging("L2")
    ol.angle("L2", "thc1", pep - 0.05)  # past it
    ol.run(30)
    assert ol.swinging("L2") and not ol.swinging("L1")


def test_aep_detector_ends_swing(net):
    pep, aep = _pep_angle("L2")
    ol = OpenLoop(net, SEED + WALK)
    for leg in LEGS:
        ol.angle(leg, "thc1", _mid(pep, aep))
    ol.run(150)
    ol.angle("L2", "thc1", pep - 0.05)
    ol.run(30)
    assert ol.swinging("L2")
    ol.angle("L2", "thc1", aep - 0.05)  # not yet at the AEP
    ol.run(30)
    assert ol.swinging("L2")
    ol.angle("L2", "thc1", aep + 0.05)
    ol.run(30)
    assert not ol.swinging("L2")


def test_stand_vetoes_swing(net):
    pep, _ = _pep_angle("L2")
    ol = OpenLoop(net, SEED)  # no walk command
    ol.angle("L2", "thc1", pep - 0.1)
    ol.run(400)
    assert not ol.swinging("L2")


def test_stance_time_out_ends_a_stance_that_never_reaches_its_pep(net):
    pep, aep = _pep_angle("L2")
    ol = OpenLoop(net, SEED + WALK)
    for leg in LEGS:
        ol.angle(leg, "thc1", _mid(pep, aep))
    t, swung = 0.0, None
    while t < 800 and swung is None:
        ol.run(5)
        t += 5
        if any(ol.swinging(leg) for leg in LEGS):
            swung = t
    assert swung is not None and 150 < swung < 800


def test_influence_1_holds_the_rostral_leg_while_the_caudal_leg_swings(net):
    pep, aep = _pep_angle("L2")
    pep3, _ = _pep_angle("L3")
    ol = OpenLoop(net, SEED + WALK)
    for leg in LEGS:
        ol.angle(leg, "thc1", _mid(pep, aep))
    ol.run(150)
    ol.angle("L3", "thc1", pep3 - 0.1)  # L3 swings
    ol.run(20)
    assert ol.swinging("L3")
    ol.angle("L2", "thc1", pep - 0.05)  # L2 at its PEP while L3 swings: held in stance
    ol.run(20)
    assert not ol.swinging("L2")
    ol.angle("L3", "thc1", 0.6)  # L3 reaches its AEP: stance; L2 is released
    ol.run(40)
    assert not ol.swinging("L3") and ol.swinging("L2")


def test_foot_sticks_only_in_stance_and_loaded(net):
    ol = OpenLoop(net, SEED)
    stick = -45.0 + 60  # the mapping's stick_above, relative to rest
    ol.run(100)
    assert ol.U("leg_L2.stance") < stick  # stance phase, unloaded
    ol.load("L2", 8.0)  # 8 mN, about a third of the body weight
    ol.run(50)
    assert ol.U("leg_L2.stance") > stick
    ol.load("L2", 0.0)
    ol.run(50)
    assert ol.U("leg_L2.stance") < stick
    # in swing it releases even when loaded (before levation): -55 mV release level
    ol2 = OpenLoop(net, SEED + WALK)
    ol2.load("L2", 8.0)
    pep, _ = _pep_angle("L2")
    ol2.angle("L2", "thc1", pep - 0.1)
    ol2.run(250)
    assert ol2.swinging("L2") and ol2.U("leg_L2.stance") < -55.0 + 60


def test_slow_command_shortens_the_stroke(net):
    """The short-stride command shunts every joint's stroke interneurons: with 'slow' at R the
    swing interneuron of L2_ThC1 sits at g_f·160/(1 + g_f + g_s) mV (g_f = 20/140 µS, its copy
    synapse; g_s = G_m(1/c − 1) = 1 µS for c = 0.5) = 10.67 mV instead of 20 mV, and the commanded
    position moves less far towards the swing target."""
    pep, aep = _pep_angle("L2")
    m, shifts = [], []
    for slow in (0.0, 20.0):
        ol = OpenLoop(net, SEED + WALK + [{"input": "slow", "kind": "constant", "value": slow}])
        for leg in LEGS:
            ol.angle(leg, "thc1", _mid(pep, aep))
        ol.run(150)
        ol.angle("L2", "thc1", pep - 0.1)
        ol.run(120)  # (a swing held for more than about 0.2 s ends by itself: the latch's
        # active side inactivates)
        assert ol.swinging("L2")
        m.append(ol.U("leg_L2.thc1_cp.m_swing"))
        shifts.append(ol.U("leg_L2.thc1.cp") - 10.0)  # U_rest of a symmetric range is R/2
    g_f = 20 / 140
    assert m[0] == pytest.approx(g_f * 160 / (1 + g_f), abs=0.05)
    assert m[1] == pytest.approx(g_f * 160 / (1 + g_f + 1.0), abs=0.05)
    assert 0 < shifts[1] < 0.8 * shifts[0]
