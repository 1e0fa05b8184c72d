"""``sns lib``: listing, one template, wrapping, figures."""

from __future__ import annotations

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
    assert "table 1.11 s" in out and "AnimatLab 0.96 s" in out
