"""The SimRoach2 URDF and the numpy kinematic model (against PyBullet and by hand)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from sns_compiler.body.urdf_model import dof_count, load_urdf, parse_urdf
from sns_compiler.errors import SNSError

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "bodies" / "simroach2" / "simroach2.urdf"
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def model():
    return load_urdf(URDF)


def test_joints_follow_paper_table_1(model):
    for leg in LEGS:
        chain = [j.name.split("_", 1)[1] for j in model.chain(f"{leg}_tarsus")
                 if j.type == "revolute"]
        if leg.endswith("1"):
            assert chain == ["ThC2", "ThC1", "ThC3", "CTr", "FTi"]
        else:
            assert chain == ["ThC2", "ThC1", "CTr", "TrF", "FTi"]
    assert len(model.movable_joints) == 30


def test_dof_count(model):
    d = dof_count(model)
    assert d["actuated"] == 30
    assert d["base"] == 6
    assert d["tarsus_ball"] == 18
    assert d["paper_total"] == 54
    assert d["multibody"] == 36


def test_mass_and_size(model):
    assert model.total_mass == pytest.approx(2.6, abs=1e-9)  # g
    # at rest the tarsus spheres touch the ground with the thorax centre at 1.2 cm
    for leg in LEGS:
        assert model.point(f"{leg}_tarsus")[2] == pytest.approx(-1.2 + 0.05, abs=1e-9)


def test_forward_kinematics_matches_pybullet(model):
    c = pb.connect(pb.DIRECT)
    try:
        b = pb.loadURDF(str(URDF), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                        physicsClientId=c)
        rng = np.random.default_rng(1)
        q = dict(zip(model.movable_joints, rng.uniform(-0.5, 0.5, 30)))
        for j in range(pb.getNumJoints(b, physicsClientId=c)):
            name = pb.getJointInfo(b, j, physicsClientId=c)[1].decode()
            if name in q:
                pb.resetJointState(b, j, q[name], physicsClientId=c)
        for j in range(pb.getNumJoints(b, physicsClientId=c)):
            child = pb.getJointInfo(b, j, physicsClientId=c)[12].decode()
            st = pb.getLinkState(b, j, computeForwardKinematics=1, physicsClientId=c)
            assert np.allclose(st[4], model.point(child, (0, 0, 0), q), atol=1e-6)
            # COM positions too (the inertial origins)
            assert np.allclose(st[0], model.point(child, model.links[child].com, q), atol=1e-6)
    finally:
        pb.disconnect(c)


def test_jacobian_matches_finite_differences(model):
    rng = np.random.default_rng(2)
    q = rng.uniform(-0.3, 0.3, 30)
    names, J = model.jacobian("L3_tarsus", q=q)
    order = model.movable_joints
    h = 1e-6
    for k, n in enumerate(names):
        i = order.index(n)
        qp, qm = q.copy(), q.copy()
        qp[i] += h
        qm[i] -= h
        fd = (model.point("L3_tarsus", q=qp) - model.point("L3_tarsus", q=qm)) / (2 * h)
        assert np.allclose(J[:, k], fd, atol=1e-7)


def test_axes_and_limits(model):
    for j in model.joints.values():
        if j.type == "revolute":
            assert np.linalg.norm(j.axis) == pytest.approx(1.0, abs=1e-15)
            assert j.lower < 0 < j.upper
    # ThC1 is vertical; positive = protraction: the left front foot moves forward (+x)
    q = {"L1_ThC1": 0.1}
    assert model.point("L1_tarsus", q=q)[0] > model.point("L1_tarsus")[0]
    q = {"R1_ThC1": 0.1}
    assert model.point("R1_tarsus", q=q)[0] > model.point("R1_tarsus")[0]
    # ThC2, CTr positive = levation: the foot rises
    for j in ("L2_ThC2", "L2_CTr", "R2_CTr"):
        leg = j[:2]
        assert model.point(f"{leg}_tarsus", q={j: 0.1})[2] > model.point(f"{leg}_tarsus")[2]


def test_subtree_inertia_point_mass():
    text = """<robot name="r">
      <link name="a"/>
      <link name="b"><inertial><origin xyz="2 0 0"/><mass value="3"/>
        <inertia ixx="0" iyy="0" izz="0.5" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
    </robot>"""
    m = parse_urdf(text, "t.urdf")
    assert m.subtree_inertia_about_axis("j") == pytest.approx(3 * 4 + 0.5)


BAD = [
    ("<robot><link name='a'/></robt>", 1, "XML syntax error"),
    ("<robot name='r'>\n<link name='a'/>\n<joint name='j' type='revolute'>\n"
     "  <parent link='a'/>\n  <child link='bb'/>\n</joint>\n</robot>", 5, "unknown child link"),
    ("<robot name='r'>\n<link name='a'/>\n<link name='b'/>\n"
     "<joint name='j' type='hinge'><parent link='a'/><child link='b'/></joint>\n</robot>", 4,
     "type 'hinge'"),
    ("<robot name='r'>\n<link name='a'/>\n<link name='b'/>\n"
     "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>\n"
     "<origin xyz='0 0'/></joint>\n</robot>", 5, "has 2 values"),
]


@pytest.mark.parametrize("text,line,msg", BAD)
def test_bad_urdf_reports_position(text, line, msg):
    with pytest.raises(SNSError) as ei:
        parse_urdf(text, "bad.urdf")
    d = ei.value.diagnostics[0]
    assert d.loc.file == "bad.urdf" and d.loc.line == line and d.loc.col >= 1
    assert msg in str(ei.value)
