"""The harness itself: stimuli, measurements, and that its assertions fail when they should."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _lib_helpers import lib

from sns_compiler.testing import Harness, HarnessAssertionError, crossings


@pytest.fixture(scope="module")
def h() -> Harness:
    return Harness.template(lib("transmission"), "transmission")


def test_ports_and_inputs(h: Harness) -> None:
    assert h.inputs == ["in"]
    assert h.resolve("out") == ["dut.post"]
    assert h.resolve("pre") == ["dut.pre"]
    assert h.resolve("dut.pre") == ["dut.pre"]
    with pytest.raises(KeyError):
        h.run("10 ms", drive={"nope": ("constant", 1)})


def test_assertions_fail(h: Harness) -> None:
    res = h.run("300 ms", drive={"in": ("step", "20 nA", "50 ms")})
    with pytest.raises(HarnessAssertionError) as exc:
        res.assert_steady("out", "19 mV", tol="0.5 mV")
    assert exc.value.measured == pytest.approx(20.0, abs=1e-6)
    with pytest.raises(HarnessAssertionError):
        res.assert_bound("out", hi="10 mV")
    with pytest.raises(HarnessAssertionError):
        res.assert_oscillates("out")
    with pytest.raises(HarnessAssertionError):
        res.assert_period("out", "100 ms")  # no period at all: NaN fails
    res.assert_locked("out", between=(200, None), max_swing="0.01 mV")
    res.assert_bound("out", lo="-0.01 mV", hi="20.01 mV")


def test_step_response_time_constant(h: Harness) -> None:
    # the input neuron alone is an RC circuit: U(t) = 20·(1 − exp(−t/τ)), τ = C/G_m = 5 ms
    res = h.run("100 ms", drive={"in": ("step", 20.0, 10.0)})
    assert res.value_at("in", 15.0) == pytest.approx(20 * (1 - math.exp(-1)), abs=0.05)


def test_ramp_slope_and_pulse_peak(h: Harness) -> None:
    res = h.run("300 ms", drive={"in": ("ramp", "0.05 nA/ms", "0 ms", "300 ms")})
    res.assert_slope("in", "0.05 mV/ms", tol="1 %", between=(100, 300))
    res = h.run("100 ms", drive={"in": ("pulse", "20 nA", "10 ms", "5 ms")})
    v, t = res.assert_peak("in", value=20 * (1 - math.exp(-1)), tol="0.5 %", time=15.0, time_tol="0.2 ms")
    assert t == pytest.approx(15.0, abs=0.2)


def test_period_and_phase_of_a_sine(h: Harness) -> None:
    res = h.run("1000 ms", drive={"in": ("sine", "5 nA", "100 ms", "10 nA")})
    res.assert_period("in", "100 ms", tol="0.5 %", between=(200, None))
    ph = res.phase("in", "out", between=(200, None))
    assert 0.0 <= ph < 0.1  # the output lags by a few ms


def test_plant_callback_closes_the_loop(h: Harness) -> None:
    # a "plant" that clamps the input neuron to follow the output: x' = (U_out − x)/τ, I = 10 + x
    state = {"x": 0.0}

    def plant(loop):  # type: ignore[no-untyped-def]
        state["x"] += loop.dt * (loop.U("out") - state["x"]) / 20.0
        loop.inject("in", 10.0)
        loop.log("x", state["x"])

    res = h.run("500 ms", plant=plant)
    assert len(res.trace("x")) == 5000
    res.assert_steady("x", res.steady("out"), tol="0.05 mV")
    res.assert_steady("in", "10 mV", tol="0.01 mV")


def test_crossings_interpolate() -> None:
    t = np.arange(5.0)
    assert crossings(t, np.array([0, 1, 2, 3, 4.0]), 1.5).tolist() == [1.5]
    assert crossings(t, np.array([4, 3, 2, 1, 0.0]), 1.5, "down").tolist() == [2.5]


def test_network_harness() -> None:
    h2 = Harness.network(lib("transmission").replace("lib/transmission", "examples/transmission"))
    res = h2.run("300 ms", drive={"drive": ("constant", 20)})
    res.assert_steady("post", "20 mV", tol="0.05 mV")


def test_groups_and_bracketed_names(tmp_path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "grp.yaml"
    f.write_text(
        "version: 1\n"
        "templates:\n"
        "  fan:\n"
        "    synapse_types: {t: {dE: '220 mV', g_max: 'transmission(k=1)'}}\n"
        "    neurons: {src: {}, dst: {count: 3}}\n"
        "    synapses: [{from: src, to: dst, type: t, pattern: all_to_all}]\n"
        "    ports: {in: {dir: in, neuron: src}, out: {dir: out, neuron: dst}}\n"
    )
    h = Harness.template(f, "fan")
    assert h.resolve("out") == ["dut.dst[0]", "dut.dst[1]", "dut.dst[2]"]
    assert h.synapse_counts() == {"t": 3}
    h.assert_connected()
    res = h.run("200 ms", drive={"in": ("constant", 20)}, record=["dst[1]"])
    assert res.names == ["dut.dst[1]"]
    res.assert_steady("dst[1]", 20.0, tol="0.05 mV")
    with pytest.raises(KeyError):
        res.u("out")  # three neurons: name one
