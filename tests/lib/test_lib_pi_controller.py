"""PI joint controller (SimRoach2 Fig. 4) on a first-order joint: Fig. 5 and Fig. 8 behaviours.

Predictions come from the rules: the P-only equilibrium is solved from the chained steady states
(sns_compiler.rules.steady_state) of CP, PP, the error neurons and the motor neurons.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from _lib_helpers import lib

from sns_compiler import rules
from sns_compiler.testing import FirstOrderJoint, Harness

R = 20.0
TH_MIN, TH_MAX = 0.5, 2.5
RANGE = TH_MAX - TH_MIN
A, B = rules.angle_to_current(theta_min=TH_MIN, theta_max=TH_MAX, R=R)  # 10 nA/rad, −5 nA
G_EXC = rules.transmission(k=1, R=R, dE=220)
G_INH = rules.subtraction(g_exc=G_EXC, dE_exc=220, dE=-40)


def pi(**params: object) -> Harness:
    return Harness.template(lib("pi_controller"), "pi_controller", params=params)


@pytest.fixture(scope="module")
def h() -> Harness:
    return pi()


@pytest.fixture(scope="module")
def h_p_only() -> Harness:
    return pi(g_int="0 uS")


def error_pair(u_cp: float, u_pp: float) -> tuple[float, float]:
    a = lambda u: rules.synaptic_activation(u, R=R)  # noqa: E731
    pos = rules.steady_state(I_app=0, G_m=1, g=[G_EXC, G_INH], a=[a(u_cp), a(u_pp)], dE=[220, -40])
    neg = rules.steady_state(I_app=0, G_m=1, g=[G_EXC, G_INH], a=[a(u_pp), a(u_cp)], dE=[220, -40])
    return pos, neg


# ------------------------------------------------------------------ structure
def test_structure(h: Harness) -> None:
    assert {"cp", "pp", "reset", "err_pos", "err_neg", "int_pos", "int_neg", "mn_pos", "mn_neg"} <= set(
        h.ports
    )
    assert h.count_neurons() == 12  # CP, PP, 2 errors, 3 integrator, Zero, 2 integral, 2 MNs
    assert h.synapse_counts() == {
        "exc": 4,
        "inh": 4,
        "gain_P": 2,
        "gain_I": 2,
        "to_int": 2,
        "mutual": 2,
        "clamp": 2,
    }
    # the angle map: B is the tonic current of CP and PP
    for n in ("cp", "pp"):
        assert h.graph.neurons["I_bias"][h.index(n)] == pytest.approx(B)
    # the paper's 10 nS error → integrator synapse
    (s,) = h.synapses_between("err_pos", "int.u1")
    assert s["g_max"] == pytest.approx(0.01)
    h.assert_connected()


def test_error_neurons_exclusive_on_the_graph(h: Harness) -> None:
    """From the graph's own synapses: exc·dE_exc of one error neuron equals −inh·dE_inh of the
    other, with crossed presynaptic neurons, so their steady states cannot both be positive."""
    ep_exc = h.synapses_between("cp", "err_pos")[0]
    ep_inh = h.synapses_between("pp", "err_pos")[0]
    en_exc = h.synapses_between("pp", "err_neg")[0]
    en_inh = h.synapses_between("cp", "err_neg")[0]
    for exc, inh in ((ep_exc, ep_inh), (en_exc, en_inh)):
        assert exc["g_max"] * exc["dE"] == pytest.approx(-inh["g_max"] * inh["dE"])
        assert (exc["E_lo"], exc["E_hi"]) == (inh["E_lo"], inh["E_hi"])
    grid = np.linspace(-5, 25, 31)
    worst = 0.0
    for u_cp, u_pp in itertools.product(grid, grid):
        ep, en = (
            rules.steady_state(
                I_app=0,
                G_m=1,
                g=[e["g_max"], i["g_max"]],
                a=[rules.synaptic_activation(x, R=R), rules.synaptic_activation(y, R=R)],
                dE=[e["dE"], i["dE"]],
            )
            for e, i, x, y in ((ep_exc, ep_inh, u_cp, u_pp), (en_exc, en_inh, u_pp, u_cp))
        )
        worst = max(worst, min(ep, en))
    assert worst <= 1e-9


# ------------------------------------------------------------------ Fig. 5
def p_only_equilibrium(theta_cmd: float, plant: FirstOrderJoint) -> float:
    """θ where the joint's drive u(θ) equals θ with the integral path off (bisection)."""
    g_p = rules.transmission(k=1, R=R, dE=220)
    a = lambda u: rules.synaptic_activation(u, R=R)  # noqa: E731

    def residual(theta: float) -> float:
        ep, en = error_pair(A * theta_cmd + B, A * theta + B)
        mp = rules.steady_state(I_app=0, G_m=1, g=g_p, a=a(ep), dE=220)
        mn = rules.steady_state(I_app=0, G_m=1, g=g_p, a=a(en), dE=220)
        return plant.theta_rest + plant.gain * (mp - mn) / R - theta

    lo, hi = TH_MIN, TH_MAX
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if residual(lo) * residual(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


STEPS = [(2.0, 0, 1500), (1.0, 1500, 3000), (2.3, 3000, 4500), (1.2, 4500, 6000)]


def command(steps: list[tuple[float, float, float]]) -> list[tuple[str, float, float, float]]:
    return [("step", A * th, t0, t1) for th, t0, t1 in steps]


def test_p_only_leaves_the_predicted_steady_state_error(h_p_only: Harness) -> None:
    plant = FirstOrderJoint(A=A)
    res = h_p_only.run("6 s", drive={"cp": command(STEPS)}, plant=plant, record_every=10)
    for th_cmd, _t0, t1 in STEPS:
        theta = res.steady("theta", between=(t1 - 300, t1))
        predicted = p_only_equilibrium(th_cmd, plant)
        assert theta == pytest.approx(predicted, abs=0.005 * RANGE)
        error = abs(th_cmd - theta)
        expected = abs(th_cmd - predicted)
        assert error == pytest.approx(expected, abs=0.005 * RANGE)
        assert error > 0.05 * RANGE  # a real steady-state error
    assert res.bounds("int_pos")[1] < 1e-9 and res.bounds("int_neg")[1] < 1e-9  # no integral


def test_pi_removes_the_steady_state_error(h: Harness) -> None:
    plant = FirstOrderJoint(A=A)
    res = h.run("6 s", drive={"cp": command(STEPS)}, plant=plant, record_every=10)
    for th_cmd, _t0, t1 in STEPS:
        theta = res.steady("theta", between=(t1 - 300, t1))
        assert abs(th_cmd - theta) < 0.01 * RANGE
    # the integrator stays on its line attractor, far from its ends (paper Fig. 8b)
    for side in ("int.u1", "int.u2"):
        res.assert_bound(side, lo=0.1 * R, hi=0.9 * R)
    # error neurons never both active, in simulation
    both = np.minimum(res.u("err_pos"), res.u("err_neg"))
    assert np.max(both) <= 0.01


def test_reset_zeroes_the_integral(h: Harness) -> None:
    plant = FirstOrderJoint(A=A)
    res = h.run(
        "3 s",
        drive={"cp": [("step", A * 2.0, 0, 1500)], "reset": ("pulse", R, 1500.0, 20.0)},
        plant=plant,
        record_every=10,
    )
    assert res.value_at("int_pos", 1490) > 1.0
    # after the command ends (CP back to θ_min) and the reset, the integral of D > 0 is gone
    res.assert_bound("int_pos", hi="0.05 mV", between=(1600, None))


# ------------------------------------------------------------------ Fig. 8
@pytest.mark.slow
def test_too_strong_integral_synapse_saturates_the_integrator() -> None:
    h = pi(g_int="0.5 uS")  # 50 × the paper's 10 nS
    plant = FirstOrderJoint(A=A)
    res = h.run("6 s", drive={"cp": command(STEPS)}, plant=plant, record_every=10)
    # the integrator is driven to (and beyond) the ends of its range: U ≥ R or U ≤ 0 on one side
    lo1, hi1 = res.bounds("int.u1")
    lo2, hi2 = res.bounds("int.u2")
    assert max(hi1, hi2) >= R and min(lo1, lo2) <= 0.05 * R
    # the integral neurons sit at their ceiling, the joint never settles on the command
    settled = 0
    for th_cmd, _t0, t1 in STEPS:
        theta = res.trace("theta")[int((t1 - 500) / 0.1) : int(t1 / 0.1)]
        settled += int(np.max(np.abs(theta - th_cmd)) < 0.01 * RANGE)
    assert settled < len(STEPS)
