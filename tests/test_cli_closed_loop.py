"""Closed loop at the command line (issue 10, points 2 and 5): --record, --record-every and
--threads apply with --body; the file is the one recording format; sns plot draws it; video
options; progress with an ETA."""

from __future__ import annotations

import io
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.cli import main
from sns_compiler.progress import Progress, format_seconds

ROOT = Path(__file__).resolve().parents[1]
BENCH_NET = str(ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml")


def test_record_flags_apply_with_a_body(tmp_path, capsys):
    out = tmp_path / "cl.npz"
    argv = ["run", BENCH_NET, "--body", "simroach2", "--duration", "10ms", "--record", "leg_L1.thc2.*",
            "--record-every", "10", "--threads", "1", "--out", str(out)]
    assert main(argv) == 0
    assert "samples of body state and" in capsys.readouterr().out
    with np.load(out) as z:
        assert int(z["format_version"]) == 2
        names = [str(n) for n in z["names"]]
        assert names and all(n.startswith("leg_L1.thc2.") for n in names)
        # 10 neural steps of 0.1 ms = 1 ms between samples; time in ms
        assert z["t"].tolist() == [float(k) for k in range(11)]
        assert z["V"].shape == (11, len(names)) and z["q"].shape == (11, 30)
        units = json.loads(str(z["units"]))
        assert (units["t"], units["q"], units["V"], units["dt_physics"]) == ("ms", "rad", "mV", "ms")
        assert float(z["dt_physics"]) == 0.5 and int(z["record_every"]) == 10
    png = tmp_path / "cl.png"
    assert main(["plot", str(out), "--out", str(png)]) == 0
    assert capsys.readouterr().out.endswith(f"({min(24, len(names))} traces, body state)\n")
    # not a multiple of the 5 neural steps of one physics step
    assert main([*argv[:-6], "--record-every", "3", "--out", str(out)]) == 2
    assert "--record-every 3 is not a multiple of the 5 neural steps" in capsys.readouterr().err


def test_video_options(tmp_path, capsys):
    from sns_compiler.body.closed_loop import find_ffmpeg

    exe = find_ffmpeg()
    if exe is None:
        pytest.skip("no ffmpeg (install imageio-ffmpeg)")
    video = tmp_path / "v.mp4"
    argv = ["run", BENCH_NET, "--body", "simroach2", "--duration", "40ms", "--out", str(tmp_path / "a.npz"),
            "--video", str(video), "--video-size", "161x120", "--video-fps", "50"]
    assert main(argv) == 0
    info = subprocess.run([exe, "-hide_banner", "-i", str(video)], capture_output=True, text=True).stderr
    from sns_compiler.body.closed_loop import has_h264

    assert ("Video: h264" in info) == has_h264(exe)
    assert "162x120" in info and "50 fps" in info  # even width for yuv420p
    assert main([*argv[:10], "--video-size", "big"]) == 2
    assert "--video-size 'big' is not WIDTHxHEIGHT" in capsys.readouterr().err


def test_time_label_is_stamped():
    from sns_compiler.body.video import TimeLabel

    frame = np.full((120, 160, 3), 128, dtype=np.uint8)
    TimeLabel(12).stamp(frame, 1.234)
    corner = frame[2:14, 2:100]
    assert (corner > 200).any() and (corner == 0).any()  # white text on black
    assert (frame[40:, :] == 128).all()  # the rest untouched


def test_plain_progress_lines_have_an_eta(monkeypatch):
    import sns_compiler.progress as pr

    now = {"t": 0.0}
    monkeypatch.setattr(pr.time, "perf_counter", lambda: now["t"])
    buf = io.StringIO()
    p = Progress(4.0, "closed loop", "s simulated", stream=buf, every_s=0.0, bar=False, fmt="{:.1f}")
    now["t"] = 10.0
    p.update(1.0)  # 1 of 4 s after 10 s of wall time: 30 s to go
    assert buf.getvalue() == "  closed loop: 1.0/4.0 s simulated (25 %), elapsed 0:10, ETA 0:30\n"
    assert format_seconds(3725) == "1:02:05" and format_seconds(float("inf")) == "?"


def test_tqdm_bar_when_installed():
    pytest.importorskip("tqdm")
    buf = io.StringIO()
    with Progress(4.0, "closed loop", "s simulated", stream=buf, bar=True) as p:
        p.update(4.0)
    text = buf.getvalue()
    assert "closed loop: 100%" in text and "4.00/4.00 s simulated" in text and "<00:00]" in text
