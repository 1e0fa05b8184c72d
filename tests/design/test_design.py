"""Tests of the design tools (sns_compiler.design). Fast ones run by default; the slow ones
(a whole-pipeline tune of one joint with body-rig validation, Dask LocalCluster) are marked."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.urdf_model import parse_urdf
from sns_compiler.design import metrics as me
from sns_compiler.design import muscles as mu
from sns_compiler.design import passive as pa
from sns_compiler.design import posture as po

ROOT = Path(__file__).resolve().parents[2]
BODY = ROOT / "bodies" / "simroach2" / "simroach2.yaml"

TOY = """<robot name="toy">
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="thigh"><inertial><origin xyz="0.5 0 0"/><mass value="0.1"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="shank"><inertial><origin xyz="0 0 -0.5"/><mass value="0.1"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="foot"><inertial><mass value="0.001"/>
    <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hip" type="revolute"><parent link="base"/><child link="thigh"/><origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="knee" type="revolute"><parent link="thigh"/><child link="shank"/><origin xyz="1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="ankle" type="fixed"><parent link="shank"/><child link="foot"/><origin xyz="0 0 -1"/></joint>
</robot>"""


@pytest.fixture(scope="module")
def toy():
    return parse_urdf(TOY)


# ---- posture ---------------------------------------------------------------------------------
def test_posture_unconstrained_optimum_is_centre(toy):
    # at x = 0.5 (both angles 0) the foot is 1 below the hip: h_des = 1 allows the analytic optimum
    r = po.solve_leg(toy, "foot", 1.0)
    assert r.success
    assert abs(r.g - 1.0) < 1e-6
    assert np.allclose(r.x, 0.5, atol=1e-6)
    assert r.f == pytest.approx(-1.0, abs=1e-9)


@pytest.mark.parametrize("h", [0.8, 1.3, 1.6])
def test_posture_constraint_active(toy, h):
    r = po.solve_leg(toy, "foot", h)
    assert r.success
    assert abs(r.g - h) < 1e-6
    assert r.f >= -1.0
    # no feasible point of a fine grid is better than the solver's answer
    xs = np.linspace(0, 1, 401)
    X1, X2 = np.meshgrid(xs, xs)
    th1, th2 = -1 + 2 * X1, -1 + 2 * X2
    # foot z for rotations about +y: link1 along x, link2 down
    z = -np.sin(th1) - np.cos(th1 + th2)
    g = -z
    f = 4 / 2 * (X1 * (X1 - 1) + X2 * (X2 - 1))
    ok = np.abs(g - h) < 1e-3
    best = f[ok].min()
    assert r.f <= best + 2e-3  # grid points may miss g = h by 1e-3


def test_posture_simroach2_all_legs():
    from sns_compiler.design.stages import load_body

    b = load_body(BODY)
    for leg, foot in b.feet.items():
        r = po.solve_leg(b.model, foot, 1.2, b.foot_radius, leg=leg)
        assert r.success and abs(r.g - 1.2) < 1e-6 and r.f >= -1.0 - 1e-12


# ---- passive ---------------------------------------------------------------------------------
def test_passive_stiffness_reproduces_torque_and_overdamped(toy):
    q = {"hip": 0.0, "knee": 0.0}
    res = pa.leg_passive(toy, "foot", q, load=2.0)
    for r in res:
        assert r.k * pa.DEFLECTION >= abs(r.tau) - 1e-12
        if not r.floored:
            assert r.k * 0.1 == pytest.approx(abs(r.tau), rel=1e-12)
        assert r.zeta > 1.0
        assert r.inertia > 0
    # hip: foot force 2 at lever x = 1 -> |tau| = 2
    assert abs(res[0].tau) == pytest.approx(2.0, rel=1e-9)


def test_damping_ratio_formula():
    k, inertia = 3.0, 0.02
    c = pa.damping_for(k, inertia, zeta=2.0)
    assert pa.damping_ratio(k, c, inertia) == pytest.approx(2.0)
    # overdamped: both roots of I s^2 + c s + k real and negative
    disc = c * c - 4 * inertia * k
    assert disc > 0


# ---- muscles ---------------------------------------------------------------------------------
@pytest.mark.parametrize("L0", [0.1, 0.305941, 2.0])
def test_l_width_zero_at_67_and_133(L0):
    w = mu.l_width_for(L0)
    assert mu.active_length_factor(0.67 * L0, L0, w) == pytest.approx(0.0, abs=1e-12)
    assert mu.active_length_factor(1.33 * L0, L0, w) == pytest.approx(0.0, abs=1e-12)
    assert mu.active_length_factor(L0, L0, w) == 1.0
    assert mu.active_length_factor(0.8 * L0, L0, w) > 0


@pytest.mark.parametrize("T", [100.0, 87700.4])
def test_y_off_zero_at_rest(T):
    y = mu.y_off_for(T)
    raw = T / (1 + math.exp(mu.S_M * (mu.X_OFF - (-60.0)))) + y
    assert abs(raw) < 1e-9 * T
    assert mu.t_ce(-60.0, T, mu.S_M, mu.X_OFF, y) == 0.0
    assert mu.t_ce(-40.0, T, mu.S_M, mu.X_OFF, y) > 0.9 * T


# ---- metrics ---------------------------------------------------------------------------------
def test_metrics_first_order():
    t = np.arange(0, 0.3, 1e-4)
    tau = 0.01
    y = 1.0 - np.exp(-t / tau)
    m = me.step_metrics(t, y, 0.0, 0.0, 1.0, 0.3)
    assert m.rise == pytest.approx(tau * math.log(9), rel=1e-3)  # 10-90 %
    assert m.overshoot == 0.0
    assert m.settling == pytest.approx(-tau * math.log(0.02), abs=2e-4)  # sampled at 0.1 ms


def test_metrics_overshoot_and_down_step():
    t = np.arange(0, 0.2, 1e-4)
    # down step 2 -> 1 with a 10 % undershoot of the target (overshoot in the step's direction)
    z = np.interp(t, [0, 0.01, 0.02, 0.05, 0.2], [0, 0.5, 1.1, 1.0, 1.0])
    y = 2.0 - z
    m = me.step_metrics(t, y, 0.0, 2.0, 1.0, 0.2)
    assert m.overshoot == pytest.approx(10.0, rel=1e-3)
    assert m.rise == pytest.approx(0.01 + 0.01 * 0.4 / 0.6 - 0.002, rel=1e-2)
    # leaves the 2 % band for the last time on the way down from 1.1 at z = 1.02
    assert m.settling == pytest.approx(0.02 + 0.03 * (0.08 / 0.1), rel=1e-2)


def test_metrics_never_reaching_is_penalised():
    t = np.arange(0, 0.15, 1e-4)
    y = 0.5 * (1 - np.exp(-t / 0.01))
    m = me.step_metrics(t, y, 0.0, 0.0, 1.0, 0.15)
    assert m.rise > 0.15 and m.settling > 0.15
    assert me.eq8([m]) > me.eq8([me.StepMetrics(0.02, 0.0, 0.03)]) == 0.0


def test_eq8_cost_by_hand():
    # eq. (8) for one step: overshoot² + (1000·(rise − 0.02 s))² + (1000·(settling − 0.03 s))²
    # rise 50 ms, overshoot 3 %, settling 80 ms: 9 + 30² + 50² = 9 + 900 + 2500 = 3409
    m = me.StepMetrics(rise=0.05, overshoot=3.0, settling=0.08)
    assert m.cost() == pytest.approx(3409.0, rel=1e-12)
    # a faster-than-desired step costs as much as a slower one: rise 10 ms, settling 20 ms, 0.5 %:
    # 0.25 + 10² + 10² = 200.25; two steps sum
    m2 = me.StepMetrics(rise=0.01, overshoot=0.5, settling=0.02)
    assert m2.cost() == pytest.approx(200.25, rel=1e-12)
    assert me.eq8([m, m2]) == pytest.approx(3409.0 + 200.25, rel=1e-12)


def test_metrics_response_already_past_10_percent_at_the_step():
    # sampled every 1 ms: z = 0.5 at t0, 0.95 one sample later, then 1: the 10 % level is met at the
    # first sample (t = 0), the 90 % level interpolated at (0.9 − 0.5)/(0.95 − 0.5) = 8/9 of a step
    t = np.arange(0.0, 0.1, 1e-3)
    y = np.ones_like(t)
    y[0], y[1] = 0.5, 0.95
    m = me.step_metrics(t, y, 0.0, 0.0, 1.0, 0.1)
    assert m.rise == pytest.approx(8 / 9 * 1e-3, rel=1e-9)
    assert m.overshoot == 0.0
    assert m.settling == pytest.approx(2e-3)  # the last sample outside ±2 % is t = 1 ms (z = 0.95)


def test_metrics_penalties_by_hand():
    # never reaching: z_max = 0.5 in a 150 ms window: rise = W·(1 + 0.9 − 0.5) = 0.21 s; z_end = 0.5,
    # so settling = W·(1 + min(1, 0.5)) = 0.225 s; eq. (8): 0 + 190² + 195² = 74125
    t = np.arange(0, 0.15, 1e-4)
    y = np.where(t > 0.01, 0.5, 0.0)
    m = me.step_metrics(t, y, 0.0, 0.0, 1.0, 0.15)
    assert (m.rise, m.overshoot, m.settling) == pytest.approx((0.21, 0.0, 0.225), rel=1e-9)
    assert me.eq8([m]) == pytest.approx(74125.0, rel=1e-9)
    # the wrong way: z ends at −0.5, |z_end − 1| = 1.5 is capped at 1, settling = 2·W = 0.3 s;
    # z never exceeds its start 0, rise = W·(1 + 0.9 − 0) = 0.285 s
    m = me.step_metrics(t, np.where(t > 0.01, -0.5, 0.0), 0.0, 0.0, 1.0, 0.15)
    assert (m.rise, m.overshoot, m.settling) == pytest.approx((0.285, 0.0, 0.3), rel=1e-9)
    # still moving at the end: z = t/0.3 s on a 1 ms grid, its last sample in [0, 150 ms) is at
    # 149 ms, z_end = 0.149/0.3, so settling = W·(1 + 1 − 0.149/0.3) (the last sample, not the one before)
    t = np.arange(0, 300) * 1e-3
    m = me.step_metrics(t, t / 0.3, 0.0, 0.0, 1.0, 0.15)
    assert m.settling == pytest.approx(0.15 * (2 - 0.149 / 0.3), rel=1e-9)


def test_metrics_do_not_depend_on_the_step_size():
    # a step 0.5 -> 2.5 (size 2) with the first-order response of test_metrics_first_order, and a
    # 10 % overshoot: the same rise and settling as for size 1, overshoot in % of the step
    t = np.arange(0, 0.3, 1e-4)
    tau = 0.01
    y = 0.5 + 2.0 * (1.0 - np.exp(-t / tau))
    m = me.step_metrics(t, y, 0.0, 0.5, 2.5, 0.3)
    assert m.rise == pytest.approx(tau * math.log(9), rel=1e-3)
    assert m.settling == pytest.approx(-tau * math.log(0.02), abs=2e-4)
    z = np.interp(t, [0, 0.02, 0.05, 0.3], [0, 1.1, 1.0, 1.0])
    assert me.step_metrics(t, 0.5 + 2.0 * z, 0.0, 0.5, 2.5, 0.3).overshoot == pytest.approx(10.0, rel=1e-6)


def test_metrics_window_is_half_open():
    # the window [t0, t0 + W) includes the sample at t0 and excludes the one at t0 + W: here the
    # response is settled at 1 inside [50, 150) ms and drops to 0.5 from 150 ms on (the next step)
    t = np.arange(0, 300) * 1e-3
    y = np.where(t < 0.05, 0.0, np.where(t < 0.15, 1.0, 0.5))
    y[50] = 0.5  # the sample at t0 itself: half-way, 0.5 ms after it the response is at 1
    m = me.step_metrics(t, y, 0.05, 0.0, 1.0, 0.1)
    # t10 at the first sample (z = 0.5 ≥ 0.1): 0; t90 interpolated 0.4/0.5 of the way to the next
    assert m.rise == pytest.approx(0.8e-3, rel=1e-9)
    assert m.settling == pytest.approx(1e-3, rel=1e-9)  # inside the band from the second sample on
    assert m.overshoot == 0.0


# ---- tuning ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    from sns_compiler.design import stages as st

    out = tmp_path_factory.mktemp("gen") / "params.yaml"
    fig = out.parent / "fig"
    b = st.load_body(BODY)
    st.run_posture(b, out, fig, log=lambda s: None)
    st.run_passive(b, out, fig, log=lambda s: None)
    st.run_muscles(b, out, fig, log=lambda s: None)
    return b, out


def test_generated_params_load_in_mapping(generated):
    from sns_compiler.design.stages import check_params_load

    b, out = generated
    mp = check_params_load(b, out)
    assert len(mp.muscles) == 60
    m = mp.muscles[0]
    assert m.params["y_off"] < 0 and m.params["l_width"] == pytest.approx(
        0.33 * m.params["rest_length"], rel=1e-5
    )


def test_one_joint_improves_and_is_deterministic(generated):
    from sns_compiler.design.optimize import tune_joint
    from sns_compiler.design.specs import joint_specs

    b, out = generated
    spec = joint_specs(b, out, ["L1_FTi"])["L1_FTi"]
    r1 = tune_joint(spec, budget=30)
    assert r1.cost_best < r1.cost_start
    r2 = tune_joint(spec, budget=30)
    assert r1.best == r2.best and r1.cost_best == r2.cost_best


def test_pi_params_reach_the_rig(generated):
    from sns_compiler.design.rig import Rig1DOF
    from sns_compiler.design.specs import joint_specs

    b, out = generated
    a = joint_specs(b, out, ["L2_CTr"])["L2_CTr"]
    c = joint_specs(b, out, ["L2_CTr"], {"C": "2 nF"})["L2_CTr"]
    ra, rc = Rig1DOF(a), Rig1DOF(c)
    assert ra.pi.net.nrn[0, ra.pi.i_pp] == pytest.approx(5.0)
    assert rc.pi.net.nrn[0, rc.pi.i_pp] == pytest.approx(2.0)
    qa = ra.run(0.2, 1.0, *a.T_max0[::-1])[1]
    qc = rc.run(0.2, 1.0, *c.T_max0[::-1])[1]
    assert not np.allclose(qa, qc)


def test_template_gain_inverts_transmission():
    from sns_compiler.design.tune import template_gain
    from sns_compiler.rules import transmission

    for k in (0.05, 1.0, 2.3, 5.0):
        assert template_gain(transmission(k=k, R=20.0, dE=220.0)) == pytest.approx(k, rel=1e-12)


def test_cli_bad_arguments(tmp_path):
    for args, word in (
        (["--budget", "3"], "--budget"),
        (["--body", "nope.yaml"], "--body"),
        (["--scheduler", "localhost"], "--scheduler"),
        (["--workers", "0"], "--workers"),
        (["--refine", "-1"], "--refine"),
        (["--joints", "X9_*"], "--joints"),
        (["--pi-param", "Q=2 nF"], "--pi-param"),
        (["--pi-param", "C"], "--pi-param"),
    ):
        p = subprocess.run(
            [
                sys.executable,
                "-m",
                "sns_compiler.cli",
                "design",
                "tune",
                *args,
                "--out",
                str(tmp_path / "p.yaml"),
            ],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert p.returncode == 2, p.stderr
        assert word in p.stderr and "Traceback" not in p.stderr


@pytest.mark.slow
def test_tune_stage_one_joint_with_body_rig(generated, tmp_path):
    from sns_compiler.design.tune import run_tune

    b, out = generated
    data = run_tune(b, out, tmp_path, workers=1, joints="L1_FTi", budget=40, refine=8, log=lambda s: None)
    e = data["joints"]["L1_FTi"]
    assert e["tuned_1dof"]["eq8_1dof"] < e["eq8_start"]
    assert e["eq8_body"] < e["eq8_start_body"]
    assert b.engine == "mujoco" and data["rig_engine"] == "mujoco"  # the mapping's engine, recorded


@pytest.mark.slow
def test_dask_local_cluster(generated, tmp_path):
    distributed = pytest.importorskip("distributed")
    from sns_compiler.design import tune as tu
    from sns_compiler.design.rig import library_snapshot
    from sns_compiler.design.tune import run_tune

    b, out = generated
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, host="127.0.0.1", processes=True, dashboard_address=None
    ) as cluster:
        data = run_tune(
            b,
            out,
            tmp_path,
            scheduler=cluster.scheduler_address,
            joints="L1_FTi",
            budget=20,
            refine=0,
            log=lambda s: None,
        )
    assert list(data["joints"]) == ["L1_FTi"]
    e = data["joints"]["L1_FTi"]
    assert e["budget"] == 20 and e["refine"] == 0 and e["refine_evaluations"] == 0
    # the tune improved the joint (Szczecinski's eq. 8 cost in the 1-DOF rig) ...
    assert e["tuned_1dof"]["eq8_1dof"] < e["eq8_start"]
    # ... and a Dask worker computes exactly what the same task computes in this process (the
    # search is seeded; the worker gets the library snapshot): tuned parameters, gains and costs
    local = tu.tune_task(str(b.mapping_path), str(out), "L1_FTi", 20, library_snapshot(), 0)
    for k in ("G_syn_P", "G_syn_I", "T_max_ext", "T_max_flx", "k_P", "k_I", "start", "tuned_1dof"):
        assert e[k] == local[k], k
    for k in ("eq8_start", "eq8_tuned", "eq8_body", "evaluations"):
        assert e[k] == local[k], k


@pytest.mark.slow
def test_tune_resumes_from_partial(generated, tmp_path, monkeypatch):
    """A joint already in tuning.partial.yaml (same budget and refine) is not tuned again."""
    from sns_compiler.design import tune as tu
    from sns_compiler.design.common import write_yaml

    b, out = generated
    entry = tu.tune_task(str(b.mapping_path), str(out), "L1_FTi", 20, None, 0)
    entry.pop("joint")
    entry["refine"] = 0
    write_yaml(out.parent / "tuning.partial.yaml", {"joints": {"L1_FTi": entry}})

    def boom(*a, **k):
        raise AssertionError("tuned again")

    monkeypatch.setattr(tu, "tune_task", boom)
    lines = []
    data = tu.run_tune(b, out, tmp_path, workers=1, joints="L1_FTi", budget=20, refine=0, log=lines.append)
    assert data["joints"]["L1_FTi"]["eq8_tuned"] == entry["eq8_tuned"]
    assert any("resuming" in s for s in lines)


def test_kkt_residual_by_hand():
    """∇f = λ∇g exactly (λ = 2): residual 0; ∇f = (1, 0), ∇g = (0, 1) at an interior point:
    λ = 0, residual 1; the same with x₁ at its lower bound and ∂f/∂x₁ > 0 (held by the bound):
    only x₂ is free, ∇f₂ = 0 = 0·∇g₂, residual 0; at the upper bound with ∂f/∂x₁ > 0 the bound
    does not hold it: residual 1."""
    assert po.kkt_residual(np.array([2.0, -4.0, 1.0]), np.array([1.0, -2.0, 0.5]), np.full(3, 0.5)) == 0.0
    assert po.kkt_residual(np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.5, 0.5])) == 1.0
    assert po.kkt_residual(np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, 0.5])) == 0.0
    assert po.kkt_residual(np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 0.5])) == 1.0


@pytest.mark.slow
def test_committed_tuning_meets_the_acceptance_in_the_body_rig():
    """The committed tuning (bodies/simroach2/generated/tuning.yaml), re-run in the body rig on
    the mapping's engine: every joint overshoots < 5 % on each of its four steps and the median
    rise time over all 120 steps is within 25 % of 20 ms (issue acceptance; measured 2026-12-24
    on MuJoCo: 3.84 % and 21.54 ms, equal to the figures tuning.yaml records). It fails when the
    body, the mapping's settings or the controllers change without `sns design all` being
    re-run. (The same gains in the PyBullet rig: median rise 29.85 ms, outside the band; a
    mapping on PyBullet needs its own tuning.)"""
    import statistics

    import yaml

    from sns_compiler.body.mapping import load_mapping
    from sns_compiler.design.body_rig import validate
    from sns_compiler.design.specs import joint_specs
    from sns_compiler.design.stages import load_body, rest_angles

    mapping_path = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
    gen = ROOT / "bodies" / "simroach2" / "generated"
    body = load_body(mapping_path)
    tuning = yaml.safe_load((gen / "tuning.yaml").read_text())
    assert tuning["rig_engine"] == body.engine == "mujoco"
    specs = joint_specs(body, gen / "params.yaml", body.joints, tuning["pi_params"])
    rest = rest_angles(gen / "params.yaml")

    def number(text: str) -> float:
        return float(str(text).split()[0])

    rises, worst = [], 0.0
    for j in body.joints:
        e = tuning["joints"][j]
        params = {"G_P": number(e["G_syn_P"]), "G_I": number(e["G_syn_I"]),
                  "T_ext": number(e["T_max_ext"]) * 1e5, "T_flx": number(e["T_max_flx"]) * 1e5}  # N -> dyn
        steps, _ = validate(load_mapping(mapping_path), specs[j], rest, params)
        assert len(steps) == 4
        assert max(x.overshoot for x in steps) < 5.0, j
        rises += [x.rise for x in steps]
        worst = max(worst, *(x.overshoot for x in steps))
        # the rig reproduces what the tuning recorded for this joint
        assert [x.rise for x in steps] == pytest.approx([x["rise"] for x in e["steps_body"]], abs=1e-6)
    med = statistics.median(rises)
    print(f"\n  committed tuning in the body rig: median rise {med * 1e3:.2f} ms, "
          f"max overshoot {worst:.2f} %")
    assert 0.015 <= med <= 0.025
