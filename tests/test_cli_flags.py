"""A flag that does not apply, or a value that makes no sense, is an error at the flag (exit 2),
not ignored (issue 10, point 3: each was seen exiting 0)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sns_compiler.cli import main

ROOT = Path(__file__).resolve().parents[1]
HC = str(ROOT / "networks" / "examples" / "half_center.yaml")


@pytest.mark.parametrize("extra,flag,text", [
    (["--video", "v.mp4"], "--video", "--video applies to a closed-loop run only"),
    (["--record-every", "0"], "--record-every", "--record-every 0 is not a positive number of steps"),
])
def test_run_flags(tmp_path, capsys, extra, flag, text):
    args = ["run", HC, "--duration", "0.1s", "--out", str(tmp_path / "a.npz"), *extra]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{flag}:") and text in err and "Traceback" not in err
    assert not (tmp_path / "a.npz").exists()  # refused before the run


def test_run_refuses_an_unknown_recording_format(tmp_path, capsys):
    # .csv is a recording format since docs/recording.md (format 2); .txt is not
    assert main(["run", HC, "--duration", "0.1s", "--out", str(tmp_path / "a.txt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--out:") and "unknown recording format '.txt'" in err
    assert list(tmp_path.iterdir()) == []


def test_plot_names_that_match_nothing(tmp_path, capsys):
    rec = tmp_path / "a.npz"
    assert main(["run", HC, "--duration", "0.1s", "--out", str(rec)]) == 0
    assert main(["plot", str(rec), "--names", "zzz", "--out", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "--names 'zzz' matches no recorded trace" in err and "hc.left" in err
    assert not (tmp_path / "p.png").exists()
    assert main(["plot", str(rec), "--names", "hc.*", "--out", str(tmp_path / "p.png")]) == 0
