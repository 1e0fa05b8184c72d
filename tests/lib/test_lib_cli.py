"""``sns lib``: listing, one template, wrapping, figures."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from _lib_helpers import LIB

from sns_compiler.cli import main

TEMPLATES = [
    "transmission",
    "modulation",
    "addition",
    "subtraction",
    "multiplication",
    "division",
    "integrator",
    "differentiator",
    "half_center",
    "course_cpg",
    "pi_controller",
    "cruse_influence_1",
    "cruse_influence_2",
    "cruse_influence_3",
]


def test_lib_lists_every_template_with_params_and_ports(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lib"]) == 0
    out = capsys.readouterr().out
    for t in TEMPLATES:
        assert f"{t}  [" in out
    assert "delta=0.1 mV" in out and "drive(in), left(inout), right(inout)" in out


def test_lib_one_template(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lib", "integrator", "--dir", str(LIB)]) == 0
    out = capsys.readouterr().out
    assert "g_reset" in out and "reset      in" in out and "(nF)" in out


def test_lib_unknown_template_suggests(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lib", "transmision"]) == 2
    assert "did you mean 'transmission'" in capsys.readouterr().err


def test_lib_wrap_makes_a_network_sns_can_validate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["lib", "pi_controller", "--wrap"]) == 0
    f = tmp_path / "pi.yaml"
    f.write_text(capsys.readouterr().out)
    assert main(["validate", str(f)]) == 0
    assert "12 neurons" in capsys.readouterr().out


@pytest.mark.slow
def test_lib_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lib", "figures", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in ("cpg_traces.png", "pi_step_responses.png", "integrator_differentiator.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    for t in TEMPLATES:
        assert (tmp_path / f"diagram_{t}.svg").is_file()
    # the numbers it prints are measured: read them back and hold them to their references
    # half-centre periods against the table of docs/equations.md §1.5(b) (docs/library.md), within 1 %
    hc = {float(d): p for d, p in re.findall(r"delta = ([+-][\d.]+) mV .*? period +(\S+)", out)}
    assert set(hc) == {-1.0, 0.01, 0.1, 1.0}, out
    assert hc[-1.0] == "locked"
    for delta, table in ((0.01, 1.62), (0.1, 1.11), (1.0, 0.62)):
        assert float(hc[delta]) == pytest.approx(table, rel=0.01), (delta, hc[delta])
    # the latch holds the pulsed side at the top of its range, U = R = 20 mV
    latch = re.search(r"right = ([-\d.]+) mV; .*? left = ([-\d.]+) mV", out)
    assert latch and [float(x) for x in latch.groups()] == pytest.approx([20.0, 20.0], abs=0.5)
    # course CPG against AnimatLab's periods (§1.5(d)): docs/library.md claims agreement within 2 %
    course = {int(c): p for c, p in re.findall(r"^ +(\d+) nA +period +(\S+)", out, re.M)}
    assert course.keys() == {0, 2, 4, 8, 12, 20}, out
    assert course[0] == course[2] == "locked"
    for current, animatlab in ((4, 1.73), (8, 1.35), (12, 1.17), (20, 0.96)):
        assert float(course[current]) == pytest.approx(animatlab, rel=0.02), (current, course[current])
    # PI controller: without the integral path a steady-state error of several % of the range
    # remains (Szczecinski et al. 2017, Fig. 5a); with g_int = 10 nS it vanishes
    errs = {
        label.strip(): [float(e) for e in re.findall(r"([\d.]+) %", rest)]
        for label, rest in re.findall(r"^  (P[^\n]*?) errors: ([^\n]*)$", out, re.M)
    }
    assert all(e > 5.0 for e in errs["P only (g_int = 0)"]), errs
    assert all(e < 0.5 for e in errs["PI (g_int = 10 nS)"]), errs
    assert len(errs["PI, g_int = 0.5 uS"]) == 4
    # integrator: a 0.5 nA input into C = 5 nF integrates at I/C = 0.1 mV/ms (docs: within 2 %)
    rate = float(re.search(r"dD/dt = ([-\d.]+) mV/ms", out).group(1))
    assert rate == pytest.approx(0.1, rel=0.02)
    # differentiator (tau_f 5 ms, tau_s 205 ms, k 0.5, R 20 mV): the pulse k·R·(e^(−t/τs) − e^(−t/τf))
    # peaks at t* = τf·τs·ln(τs/τf)/(τs − τf) = 1025·ln 41/200 = 19.032 ms with
    # 10·(e^(−19.032/205) − e^(−19.032/5)) = 10·(0.91134 − 0.02224) = 8.891 mV: within 5 % and 7 %
    tp, vp = (float(x) for x in re.search(r"peak at ([\d.]+) ms .*?, ([\d.]+) mV", out).groups())
    assert tp == pytest.approx(19.032, rel=0.05)
    assert vp == pytest.approx(8.891, rel=0.07)


@pytest.mark.slow
def test_measure_figures_returns_what_it_prints(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from sns_compiler.library_cli import measure_figures

    m = measure_figures(LIB, tmp_path)
    out = capsys.readouterr().out
    assert math.isnan(m["half_center_period_s"][-1.0])
    assert re.search(rf"period +{m['half_center_period_s'][0.1]:.3f} s \(table 1.11 s\)", out)
    assert re.search(rf"period +{m['course_period_s'][20.0]:.3f} s \(AnimatLab 0.96 s\)", out)
    assert math.isnan(m["course_period_s"][2.0])
    assert f"dD/dt = {m['integrator_rate']:.4f} mV/ms" in out
    assert m["integrator_rate"] == pytest.approx(0.1, rel=0.02)  # I/C = 0.5 nA / 5 nF
    assert m["differentiator_peak"][0] == pytest.approx(19.032, rel=0.05)  # t*, derived above
    assert m["pi_error_pct"]["PI (g_int = 10 nS)"] == pytest.approx([0, 0, 0, 0], abs=0.5)
