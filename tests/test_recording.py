"""The one recording format (docs/recording.md) and the one name syntax (docs/cli.md, "Names")."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sns_compiler.errors import SNSError
from sns_compiler.names import NameMatcher, select, split_patterns
from sns_compiler.recording import FORMAT_VERSION, Recording, body_recording, output_format

NAMES = ["layer[0]", "layer[1]", "layer[2]", "layer[3]", "layer[13]", "hc.left", "single", "a.b[2]"]


@pytest.mark.parametrize("pattern, hits", [
    ("layer[3]", ["layer[3]"]),
    ("layer[1:3]", ["layer[1]", "layer[2]"]),  # half-open, as in network files
    ("layer[2:]", ["layer[2]", "layer[3]", "layer[13]"]),
    ("layer[:2]", ["layer[0]", "layer[1]"]),
    ("layer", ["layer[0]", "layer[1]", "layer[2]", "layer[3]", "layer[13]"]),  # a group's name
    ("layer[*]", ["layer[0]", "layer[1]", "layer[2]", "layer[3]", "layer[13]"]),
    ("*[2]", ["layer[2]", "a.b[2]"]),
    ("hc.*", ["hc.left"]),
    ("h?.left", ["hc.left"]),
    ("single", ["single"]),
    ("sing", []),
    ("[", []),  # an unclosed bracket is literal
])
def test_name_patterns(pattern, hits):
    m = NameMatcher(pattern)
    assert [n for n in NAMES if m(n)] == hits


def test_commas_order_and_errors():
    assert split_patterns(["a,b", " c ", ",", "d"]) == ["a", "b", "c", "d"]
    # pattern order, each name once
    assert select(NAMES, ["single", "layer[0:2]", "layer[1]"]) == [6, 0, 1]
    with pytest.raises(SNSError) as ei:
        select(NAMES, ["layer[5]"], "--names", "recorded trace")
    msg = str(ei.value)
    assert msg.startswith("--names: --names 'layer[5]' matches no recorded trace (did you mean")
    with pytest.raises(SNSError, match=r"'\[x\]' is not a member index or a slice"):
        NameMatcher("layer[x]", "--record")


def _open_loop() -> Recording:
    t = np.arange(4) * 0.5
    V = np.array([[-60.0, -40.0], [-59.5, -41.0], [-59.0, -42.0], [-58.5, -43.0]])
    return Recording(t, ["a", "b[1]"], V, {"E_r": np.array([-60.0, -60.0]), "R": np.array([20.0, 20.0]),
                                            "dt": np.array(0.5), "record_every": np.array(1)})


def test_npz_round_trip_with_version_and_units(tmp_path):
    rec = _open_loop()
    rec.save(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz") as z:
        assert int(z["format_version"]) == FORMAT_VERSION == 2 and str(z["format"]) == "sns-recording"
        units = json.loads(str(z["units"]))
        assert units == {"t": "ms", "names": "text", "V": "mV", "complete": "bool", "nonfinite": "text",
                         "E_r": "mV", "R": "mV", "dt": "ms", "record_every": "steps"}
        assert set(units) | {"format", "format_version", "units"} == set(z.files)  # every array has one
    back = Recording.load(tmp_path / "r.npz")
    assert np.array_equal(back.t, rec.t) and np.array_equal(back.V, rec.V) and back.names == rec.names
    assert back.select("b")["b[1]"].tolist() == [-40.0, -41.0, -42.0, -43.0]


def test_csv_follows_the_extension(tmp_path):
    rec = _open_loop()
    rec.save(tmp_path / "r.csv")
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert lines[0] == "# sns-recording 2 (csv); complete=true"
    assert lines[1] == "# units: t=ms, V:a=mV, V:b[1]=mV"
    assert lines[2] == "t,V:a,V:b[1]"
    assert lines[3:5] == ["0.0,-60.0,-40.0", "0.5,-59.5,-41.0"]
    assert len(lines) == 3 + 4
    with pytest.raises(SNSError, match=r"unknown recording format '.txt'"):
        output_format(tmp_path / "r.txt")
    with pytest.raises(SNSError, match="not read back"):
        Recording.load(tmp_path / "r.csv")


def test_to_pandas():
    pytest.importorskip("pandas")
    df = _open_loop().to_pandas()
    assert list(df.columns) == ["V:a", "V:b[1]"] and df.index.name == "t"
    assert df.loc[1.0, "V:b[1]"] == -42.0 and df.attrs["units"]["t"] == "ms"


def _closed_loop(n: int = 5) -> Recording:
    data = {
        "t": np.arange(n) * 1e-3,  # s, as the body records
        "base_pos": np.tile([0.0, 0.0, 1.0], (n, 1)), "base_orn": np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        "q": np.zeros((n, 2)), "qd": np.zeros((n, 2)), "torque": np.zeros((n, 2)),
        "tension": np.zeros((n, 2)), "activation": np.zeros((n, 2)), "V_mn": np.full((n, 2), -60.0),
        "foot_load": np.zeros((n, 1)), "foot_contact": np.zeros((n, 1)),
        "stuck": np.array([[False], [True], [True], [False], [True]])[:n],
    }
    labels = {"joint_names": np.array(["J1", "J2"]), "muscle_names": np.array(["m1", "m2"]),
              "foot_names": np.array(["L1"])}
    info = {"dt": 0.1, "dt_physics": 5e-4, "record_every": 10, "failure": "the body flipped",
            "failed_at": 4e-3, "real_time_factor": 0.5}
    return body_recording(data, labels, ["n1"], np.full((n, 1), -50.0), info)


def test_closed_loop_in_ms_and_plotted(tmp_path):
    rec = _closed_loop()
    assert rec.t.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]  # ms
    assert float(rec.meta["dt_physics"]) == 0.5 and float(rec.meta["failed_at"]) == 4.0
    assert not rec.complete and rec.has_body and rec.labels("q") == ["J1", "J2"]
    rec.save(tmp_path / "c.npz")
    back = Recording.load(tmp_path / "c.npz")
    assert back.has_body and back.labels("stuck") == ["L1"] and back.names == ["n1"]
    assert json.loads(str(np.load(tmp_path / "c.npz")["units"]))["q"] == "rad"
    from sns_compiler.plotting import plot_recording

    assert plot_recording(back, tmp_path / "c.png") == 1 and (tmp_path / "c.png").stat().st_size > 10000
    cols = [c[0] for c in back.columns()]
    assert cols[:3] == ["t", "V:n1", "base_pos:x"] and "stuck:L1" in cols


def test_format_1_files_are_read(tmp_path):
    # open loop, format 1: t already in ms, no version, no units
    np.savez(tmp_path / "o.npz", t=np.array([0.0, 0.1]), names=np.array(["a"]), V=np.zeros((2, 1)),
             complete=np.array(True))
    assert Recording.load(tmp_path / "o.npz").t.tolist() == [0.0, 0.1]
    # closed loop, format 1: t, dt_physics and failed_at_s in s, a 'units' string, no neuron traces
    np.savez(tmp_path / "c.npz", t=np.array([0.0, 0.0005]), q=np.zeros((2, 3)), stuck=np.zeros((2, 1), bool),
             units=np.array("t s; q rad"), dt_physics=np.array(0.0005), failed_at_s=np.array(math.nan),
             interrupted=np.array(False), failure=np.array(""))
    rec = Recording.load(tmp_path / "c.npz")
    assert rec.t.tolist() == [0.0, 0.5] and float(rec.meta["dt_physics"]) == 0.5 and rec.names == []
    assert rec.has_body and rec.complete


def test_a_newer_format_is_refused_by_version(tmp_path):
    arrays = _open_loop().arrays()
    arrays["format_version"] = np.array(7)
    np.savez(tmp_path / "n.npz", **arrays)
    with pytest.raises(SNSError) as ei:
        Recording.load(tmp_path / "n.npz")
    msg = str(ei.value)
    assert "recording format version 7 is not readable" in msg and "versions 1 and 2" in msg
