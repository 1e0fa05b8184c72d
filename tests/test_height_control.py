"""Height control of the SimRoach2 walking network (networks/simroach2/, unit 'height' of every
leg; networks/lib/height.yaml), open loop: the sensor currents the body would inject set by hand.

The leg-length estimate is checked against the hand-computed weighted sum of the perceived
positions, Σ k_j·U_j with U_j = R·(θ_j − θmin)/(θmax − θmin) and the gains of
generated/gains.yaml, at two postures; the gate against swing and an unloaded stance; and the
reference against the forward kinematics of the desired posture.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import sns_compiler as sns
from sns_compiler.rules import addition, transmission

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "networks" / "simroach2" / "simroach2.yaml"
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
JOINTS = {"1": ("ThC2", "CTr"), "3": ("ThC2", "CTr", "FTi")}
DELTA = {"ThC2": 0.04, "CTr": 0.06, "FTi": 0.05}  # rad: posture B, the leg shorter than desired


def _make_gains():
    path = ROOT / "networks" / "simroach2" / "make_gains.py"
    spec = importlib.util.spec_from_file_location("make_gains", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_gains"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def mapping():
    from sns_compiler.body.mapping import load_mapping

    return load_mapping(MAPPING)


@pytest.fixture(scope="module")
def gains():
    from sns_compiler.yamlio import load_yaml

    return load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]


@pytest.fixture(scope="module")
def nets():
    return {on: sns.compile_file(NET, {"height_control": on}) for on in (1, 0)}


def _desired(mapping, leg):
    return _make_gains().height_weights(mapping, leg)[0]


def _U(mapping, joint, theta):
    J = mapping.model.joints[joint]
    return 20.0 * (theta - J.lower) / (J.upper - J.lower)


def _run(net, mapping, q, *, load=4.0, swing=None, ms=300.0):
    """The network with every perceived position at ``q`` (rad; missing joints at 0), every leg
    seeded in stance with ``load`` mN; ``swing``: legs whose swing is started at 50 ms (walk on)."""
    sim = sns.Simulator(net, dt=0.1)
    stim = [{"input": "seed_stance", "kind": "pulse", "value": 20.0, "start": 0.0, "width": 10.0}]
    if swing:
        stim += [{"input": "walk", "kind": "step", "value": 20.0, "start": 20.0},
                 {"input": "seed_swing", "kind": "pulse", "value": 20.0, "start": 50.0, "width": 10.0}]
    sim.set_stimuli(stim)
    for j in mapping.joints:
        leg, name = j.split("_", 1)
        J = mapping.model.joints[j]
        A = 20.0 / (J.upper - J.lower)  # nA/rad: the mapping's sensor gain
        sim.I_ext[net.neuron_index(f"leg_{leg}.{name.lower()}.pp")] = A * q.get(j, 0.0)
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        sim.I_ext[net.neuron_index(f"leg_{leg}.load")] = load
    sim.advance(int(round(ms / 0.1)))
    return lambda name: float(sim.V[net.neuron_index(name)] + 60.0)


def _copy(U):
    g = transmission(k=1, R=20, dE=160)
    a = min(max(U / 20, 0), 1)
    return g * a * 160 / (1 + g * a)


@pytest.mark.parametrize("leg", ["L1", "L3"])
def test_leg_length_is_the_weighted_sum_of_the_joint_angles(leg, nets, mapping, gains):
    """At the desired posture (A) and at a shorter leg (B): 'length' equals the relay-addition
    chain's steady state (0.02 mV) and the weighted sum Σ k_j·U_j within 5 % (the relays'
    'copy' synapses, 160·U/(140 + U), add 7 % at 10 mV and the addition's shared denominator
    takes 2-3 % off); at A the error is zero (the reference is A's level), at B it is
    positive, and the change of 'length' from A to B is 0.8-1.0 of Σ k_j·ΔU_j."""
    A = _desired(mapping, leg)
    B = dict(A, **{f"{leg}_{j}": A[f"{leg}_{j}"] + DELTA[j] for j in JOINTS[leg[1]]})
    got, want = [], []
    for q, name in ((A, "A"), (B, "B")):
        U = {j: _U(mapping, f"{leg}_{j}", q[f"{leg}_{j}"]) for j in JOINTS[leg[1]]}
        k = {j: float(gains[f"{leg}_hc_k{j}"]) for j in JOINTS[leg[1]]}
        ideal = sum(k[j] * U[j] for j in U)
        ga = [addition(k=k[j], R=20, dE=220) * _copy(U[j]) / 20 for j in U]
        chain = sum(x * 220 for x in ga) / (1 + sum(ga))
        u = _run(nets[1], mapping, q)
        length = u(f"leg_{leg}.height.length")
        print(f"\n  {leg} posture {name}: length {length:.4f} mV, chain {chain:.4f}, Σk·U {ideal:.4f}, "
              f"err {u(f'leg_{leg}.height.err'):.4f} mV")
        assert length == pytest.approx(chain, abs=0.02)
        assert length == pytest.approx(ideal, rel=0.05)
        got.append(length)
        want.append(ideal)
        err = u(f"leg_{leg}.height.err")
        if name == "A":
            assert abs(err) < 0.02
        else:
            assert err > 0.3
    assert 0.8 < (got[1] - got[0]) / (want[1] - want[0]) < 1.0


@pytest.mark.parametrize("leg", ["L1", "L2", "L3"])
def test_reference_posture_is_the_desired_height(leg, mapping):
    """The desired posture puts the tarsus HEIGHT_DROP below its rest height (forward
    kinematics), and the linear estimate about it, h ≈ h_des + Σ w_j Δθ_j, follows the true
    height along the designed stroke (AEP, PEP of generated/gains.yaml): within 0.03 cm for the
    middle and hind legs; the front legs' stroke turns ThC2 by 0.5 rad, where the tangent
    overestimates the height at the AEP by 0.12 cm (within 0.15 cm: a known limit)."""
    mod = _make_gains()
    post, w = mod.height_weights(mapping, leg)
    h = lambda q: -mapping.model.point(f"{leg}_tarsus", q=q)[2]  # noqa: E731
    assert h(post) == pytest.approx(h({}) - mod.HEIGHT_DROP, abs=0.005)
    from sns_compiler.yamlio import load_yaml

    p = load_yaml(ROOT / "networks" / "simroach2" / "generated" / "gains.yaml")[0]["params"]
    joints = [j for j in mapping.joints if j.startswith(leg + "_")]
    for end in ("aep", "pep"):
        q = {j: float(p[f"{j}_{end}"]) for j in joints}
        lin = h(post) + sum(w[j] * (q[j] - post[j]) for j in w)
        print(f"\n  {leg} {end}: height {h(q):.4f} cm, linear estimate {lin:.4f} cm")
        assert lin == pytest.approx(h(q), abs=0.15 if leg[1] == "1" else 0.03)


def test_gate_acts_only_in_loaded_stance(nets, mapping):
    """A leg shorter than desired (posture B of L3): in a loaded stance the height unit lowers
    CTr's commanded position (depression) by about the design's height_gain/|w_CTr| rad per cm
    (0.5 to 1.5 times it: the design is the chain's small-signal gain); in an unloaded stance and
    in swing the command is the same as with height control off (no effect)."""
    leg = "L3"
    mod = _make_gains()
    A, w = mod.height_weights(mapping, leg)
    B = dict(A, **{f"{leg}_{j}": A[f"{leg}_{j}"] + 0.5 * DELTA[j] for j in JOINTS["3"]})
    cp = f"leg_{leg}.ctr.cp"
    on, off = _run(nets[1], mapping, B), _run(nets[0], mapping, B)
    assert on(f"leg_{leg}.height.out") > 0.3
    J = mapping.model.joints[f"{leg}_CTr"]
    dtheta = (on(cp) - off(cp)) * (J.upper - J.lower) / 20.0
    dh = sum(w[j] * 0.5 * DELTA[j.split("_", 1)[1]] for j in w)  # cm, < 0: the leg is shorter
    design = dh / abs(w[f"{leg}_CTr"])  # rad, height_gain = 1
    print(f"\n  loaded stance: CTr command {dtheta:+.4f} rad for {dh:+.4f} cm (design {design:+.4f} rad)")
    assert 0.5 * design > dtheta > 1.5 * design
    from sns_compiler.yamlio import load_yaml

    gains_file = ROOT / "networks" / "simroach2" / "generated" / "gains.yaml"
    pep = float(load_yaml(gains_file)[0]["params"][f"{leg}_ThC1_pep"])
    for label, kw in (("unloaded stance", {"load": 0.0}), ("swing", {"swing": True})):
        # in swing ThC1 is put at its PEP, short of the AEP detector, which would end the swing
        # (ThC1 is not in the leg-length estimate)
        q = dict(B, **{f"{leg}_ThC1": pep}) if label == "swing" else B
        on, off = _run(nets[1], mapping, q, **kw), _run(nets[0], mapping, q, **kw)
        print(f"  {label}: stance neuron {on(f'leg_{leg}.stance'):.2f} mV, out "
              f"{on(f'leg_{leg}.height.out'):.3f} mV")
        if label == "swing":
            assert on(f"leg_{leg}.phase.cpg.left") > 15  # the leg is in swing
        assert on(f"leg_{leg}.height.out") < 0.0
        assert on(cp) == pytest.approx(off(cp), abs=1e-9)
