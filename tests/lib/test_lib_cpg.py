"""Half-centre CPG: δ-period table of docs/equations.md §1.5(b), latch for δ < 0, phase switching,
descending drive; and the AnimatLab course CPG of §1.5(d) rebuilt in YAML."""

from __future__ import annotations

import math

import pytest
from _lib_helpers import lib

from sns_compiler.testing import Harness

R = 20.0
SNST = dict(S_m=0.05, E_m=20.0, S_h=-0.05, E_h=0.0, dE_Na=110.0)


def cpg(delta: float, **params: float) -> Harness:
    return Harness.template(lib("cpg"), "half_center", params={"delta": f"{delta} mV", **params})


def test_structure() -> None:
    h = cpg(0.1)
    assert set(h.ports) == {"drive", "left", "right"}
    assert h.ports["left"][0] == "inout"
    assert h.count_neurons() == 3
    assert int(h.graph.has_nap.sum()) == 2
    assert h.synapse_counts() == {"inhibit": 2, "excite": 2}
    # hand-derived from the steady state of docs/library.md / cpg.yaml, with m∞(U) = 1/(1 + e^(0.05(20 − U)))
    # and h∞(U) = 1/(1 + 0.5·e^(−0.05(0 − U))) (K_m = 1, K_h = 0.5), U relative to rest:
    # a free neuron at U = R = 20: G_m·R = G_Na·m∞(20)·h∞(20)·(dE_Na − R) with m∞(20) = 1/2 and
    # h∞(20) = 1/(1 + 0.5e) → G_Na = 20·(1 + 0.5e)/(0.5·90) = 1.04851 µS
    g_na = 20 * (1 + 0.5 * math.e) / (0.5 * 90)
    assert g_na == pytest.approx(1.0485, abs=1e-4)  # the value docs/equations.md §1.5(a) lists
    assert h.graph.nap["G_Na"][h.index("left")] == pytest.approx(g_na, rel=1e-9)
    # the inhibited neuron at U = δ = 0.1 with its partner fully on (a = 1, dE_syn = −40):
    # 0 = −G_m·δ + G_Na·m∞(δ)·h∞(δ)·(dE_Na − δ) + g_syn·(dE_syn − δ)
    # → g_syn = (G_Na·mh·(110 − 0.1) − 0.1)/(0.1 + 40), mh = m∞(0.1)·h∞(0.1)
    mh = 1 / (1 + math.exp(0.05 * (20 - 0.1))) / (1 + 0.5 * math.exp(0.05 * 0.1))
    g_syn = (g_na * mh * (110 - 0.1) - 0.1) / (0.1 + 40)
    assert g_syn == pytest.approx(0.5137, abs=1e-4)  # the table of §1.5(b)
    (s,) = h.synapses_between("left", "right")
    assert s["g_max"] == pytest.approx(g_syn, rel=1e-9)
    h.assert_connected()


# docs/equations.md §1.5(b): (δ mV, g_syn µS, period s or None = locked), SNST sigmoids, τ_h,max 300 ms
TABLE = [
    (-1.0, 0.5499, None),
    (-0.01, 0.5173, None),
    (0.01, 0.5167, 1.62),
    (0.1, 0.5137, 1.11),
    (1.0, 0.4852, 0.62),
]


@pytest.mark.parametrize("delta,g_syn,period", TABLE)
def test_delta_period_table(delta: float, g_syn: float, period: float | None) -> None:
    h = cpg(delta)
    assert h.graph.syn["g_max"][0] == pytest.approx(g_syn, abs=1e-4)
    res = h.run("20 s", record=["left", "right"], record_every=10)
    if period is None:
        res.assert_locked("left", between=(5000, None), max_swing="0.1 mV")
        res.assert_locked("right", between=(5000, None), max_swing="0.1 mV")
        # one on (at R), the other held at δ
        hi, lo = sorted([res.steady("left"), res.steady("right")], reverse=True)
        assert hi == pytest.approx(R, abs=0.05)
        assert lo == pytest.approx(delta, abs=0.05)
    else:
        res.assert_oscillates("left", between=(4000, None), min_swing="20 mV")
        res.assert_period("left", period * 1000, tol="10 %", between=(4000, None))
        res.assert_period("right", period * 1000, tol="10 %", between=(4000, None))
        res.assert_phase("left", "right", 0.5, tol=0.05, between=(4000, None))


@pytest.mark.parametrize("first", ["right", "left"])
def test_latch_flips_both_ways_on_5ms_10nA_pulses(first: str) -> None:
    h = cpg(-1.0)
    # left starts active; a pulse into the silent side flips it, then a pulse into the other flips back
    other = "left" if first == "right" else "right"
    if first == "left":  # start from the other state: right active
        V0 = {"left": 0.0, "right": R}
    else:
        V0 = {"left": R, "right": 0.0}
    silent, active = (first, other)
    res = h.run(
        "4 s",
        drive={
            silent: ("pulse", "10 nA", "1000 ms", "5 ms"),
            active: ("pulse", "10 nA", "2500 ms", "5 ms"),
        },
        V0=V0,
        record=["left", "right"],
    )
    # before: silent side inhibited at δ, active side at R
    res.assert_steady(silent, -1.0, tol="0.1 mV", between=(800, 1000))
    res.assert_steady(active, R, tol="0.1 mV", between=(800, 1000))
    # after the first pulse the roles swap and stay swapped
    res.assert_steady(silent, R, tol="0.2 mV", between=(2200, 2500))
    res.assert_steady(active, -1.0, tol="0.2 mV", between=(2200, 2500))
    # and the second pulse flips it back
    res.assert_steady(silent, -1.0, tol="0.2 mV", between=(3700, 4000))
    res.assert_steady(active, R, tol="0.2 mV", between=(3700, 4000))


def test_descending_drive_starts_and_speeds_up_a_latch() -> None:
    h = cpg(-0.1)
    periods = []
    for drive in (0.0, 10.0, 20.0):
        res = h.run("20 s", drive={"drive": ("constant", drive)}, record=["left", "right"], record_every=10)
        if drive == 0.0:
            res.assert_locked("left", between=(5000, None), max_swing="0.1 mV")
        else:
            periods.append(res.assert_oscillates("left", between=(5000, None), min_swing="20 mV"))
    assert periods[1] < periods[0]


# ------------------------------------------------------------------ AnimatLab cross-check
# docs/equations.md §1.5(d): speed-neuron current (nA) → period (s), None = locked
COURSE = [(0.0, None), (2.0, None), (4.0, 1.73), (8.0, 1.35), (12.0, 1.17), (20.0, 0.96)]


@pytest.fixture(scope="module")
def course() -> Harness:
    return Harness.template(lib("course_cpg"), "course_cpg")


def test_course_cpg_structure(course: Harness) -> None:
    assert course.count_neurons() == 5
    assert course.synapse_counts() == {"hc_to_in": 2, "in_to_hc": 2, "speed_to_hc": 2}
    course.assert_connected()


@pytest.mark.parametrize("current,period", COURSE)
def test_course_cpg_period_against_drive(course: Harness, current: float, period: float | None) -> None:
    res = course.run("25 s", drive={"speed": ("constant", current)}, record=["hc1", "hc2"], record_every=10)
    if period is None:
        res.assert_locked("hc1", between=(8000, None), max_swing="0.1 mV")
        res.assert_locked("hc2", between=(8000, None), max_swing="0.1 mV")
        # resting δ ≈ −0.2 mV: the inhibited half-centre sits just below its threshold (δ < 0 locks)
        lo = min(res.steady("hc1"), res.steady("hc2"))
        hi = max(res.steady("hc1"), res.steady("hc2"))
        if current == 0:
            assert -1.0 < lo < 0.0
            assert hi == pytest.approx(R, abs=0.1)  # the free half-centre rests at U* = R (§1.5a)
        else:
            # 2 nA of speed current excites both half-centres (speed_to_hc: 0.05 µS·U_speed/20 mV,
            # E = +160 mV): the inhibited one rises towards, but stays below, the bifurcation δ = 0,
            # and the active one rises above R
            rest = course.run(
                "25 s", drive={"speed": ("constant", 0.0)}, record=["hc1", "hc2"], record_every=10
            )
            lo0 = min(rest.steady("hc1"), rest.steady("hc2"))
            assert lo0 < lo < 0.0, (lo0, lo)
            assert hi > R
    else:
        res.assert_period("hc1", period * 1000, tol="10 %", between=(8000, None))
        res.assert_phase("hc1", "hc2", 0.5, tol=0.05, between=(8000, None))
