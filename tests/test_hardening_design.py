"""The design tools' generated files (issue 11, items 5 and 8).

The stages read posture.yaml, passive.yaml and tuning.yaml through the validated loader: a mutated
file is an SNSError at its line and column. Two tune runs on different joints at once merge under a
lock (fcntl.flock), and a --joints subset keeps the full run's wall time.
"""

from __future__ import annotations

import copy
import multiprocessing as mp
import shutil
import time
from pathlib import Path

import pytest
import yaml

from sns_compiler.design import common, report, stages
from sns_compiler.design.tune import merge_results
from sns_compiler.errors import SNSError

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "bodies" / "simroach2" / "generated"
HEAD = {"budget": 10, "refine": 0, "pi_params": {}, "workers": 1, "pi_library_sha1": "x"}


@pytest.fixture()
def gen(tmp_path) -> Path:
    for f in ("posture.yaml", "passive.yaml", "tuning.yaml"):
        shutil.copy(GEN / f, tmp_path / f)
    return tmp_path


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def _line_of(path: Path, needle: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if needle in ln)


def test_generated_files_as_committed_are_valid(gen):
    params = gen / "params.yaml"
    assert len(stages.rest_angles(params)) == 30
    assert len(stages.passive_values(params)) == 30
    assert len(report.table_rows(common.read_yaml(gen / "tuning.yaml", "t", common.TuningFile))) == 30


@pytest.mark.parametrize(
    ("file", "old", "new", "reader", "words"),
    [
        ("posture.yaml", "theta: ", "theta: abc ", "rest", ("theta", "expected a number and the unit 'rad'")),
        ("posture.yaml", "joints:", "joint:", "rest", ("missing required key 'joints'",)),
        ("passive.yaml", "k_joint: ", "k_joint: inf ", "passive", ("k_joint",)),
        ("passive.yaml", "    c_joint:", "    c_joint_x:", "passive", ("missing required key 'c_joint'",)),
        ("tuning.yaml", "T_max_flx: ", "T_max_flx: 1 ", "tuned", ("T_max_flx",)),
        (
            "tuning.yaml",
            "    steps_body:",
            "    steps_body: []\n    old_steps:",
            "table",
            ("steps_body",),
        ),
        ("tuning.yaml", "joints:", "joints: 5\nx:", "tuned", ("'joints'",)),
    ],
    ids=["theta-text", "no-joints", "k-inf", "no-c", "T_max-two-numbers", "no-steps", "joints-not-mapping"],
)
def test_mutated_generated_file_is_an_error_at_its_position(gen, file, old, new, reader, words):
    path = gen / file
    _edit(path, old, new)
    params = gen / "params.yaml"
    call = {
        "rest": lambda: stages.rest_angles(params),
        "passive": lambda: stages.passive_values(params),
        "tuned": lambda: stages.tuned_T_max(params),
        "table": lambda: report.table_rows(common.read_yaml(path, "tuning.yaml", common.TuningFile)),
    }[reader]
    with pytest.raises(SNSError) as info:
        call()
    text = str(info.value)
    assert f"{path}:" in text
    d = info.value.diagnostics[0]
    assert d.loc is not None and d.loc.line >= 1 and d.loc.col >= 1
    for w in words:
        assert w in text, text


def test_mapping_head_and_design_yaml(tmp_path):
    from sns_compiler.design.cli import _design_defaults

    m = tmp_path / "m.yaml"
    m.write_text("body: 5\nfeet: {L1: {lnk: x}}\n")
    with pytest.raises(SNSError) as info:
        common.read_yaml(m, "mapping", common.MappingHead)
    assert "m.yaml:1:7" in str(info.value)
    (tmp_path / "design.yaml").write_text("pi_params: [1, 2]\n")
    with pytest.raises(SNSError, match="design.yaml:1:12: 'pi_params' must be a mapping"):
        _design_defaults(m)


def _entry(k: float) -> dict:
    g = {"G_syn_P": f"{k} uS", "G_syn_I": "1 uS", "T_max_ext": "1 N", "T_max_flx": "1 N"}
    s = {"rise_max": 0.01, "overshoot_max": 1.0, "settling_max": 0.05}
    return {
        **g,
        "start": dict(g),
        "steps_body": [{"rise": 0.01, "overshoot": 1.0, "settling": 0.05}],
        "summary_1dof": s,
        "summary_body": s,
        "eq8_start": 1.0,
        "eq8_tuned": 1.0,
        "eq8_body": 1.0,
    }


def _merger(final: str, prefix: str, n: int, all_joints: list[str]) -> None:
    final_p = Path(final)
    for i in range(n):
        name = f"{prefix}{i}"
        merge_results(
            final_p,
            final_p.with_name("tuning.partial.yaml"),
            {name: _entry(i)},
            [name],
            all_joints,
            HEAD,
            1.0,
        )


def test_two_concurrent_tune_runs_lose_nothing(tmp_path):
    final = tmp_path / "tuning.yaml"
    n = 15
    joints = [f"A{i}" for i in range(n)] + [f"B{i}" for i in range(n)]
    ctx = mp.get_context("fork")
    procs = [ctx.Process(target=_merger, args=(str(final), p, n, joints)) for p in "AB"]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    data = common.read_yaml(final, "tuning.yaml", common.TuningFile)
    assert sorted(data["joints"]) == sorted(joints)


def test_merge_waits_for_the_lock(tmp_path):
    final = tmp_path / "tuning.yaml"
    ctx = mp.get_context("fork")
    with common.locked(final):
        p = ctx.Process(target=_merger, args=(str(final), "C", 1, ["C0"]))
        p.start()
        time.sleep(1.0)
        assert p.is_alive() and not final.exists()  # blocked on our lock
    p.join(60)
    assert p.exitcode == 0 and "C0" in yaml.safe_load(final.read_text())["joints"]


def test_subset_keeps_the_full_runs_wall_time(tmp_path):
    final = tmp_path / "tuning.yaml"
    partial = tmp_path / "tuning.partial.yaml"
    joints = ["J0", "J1", "J2"]
    merge_results(final, partial, {j: _entry(1) for j in joints}, joints, joints, HEAD, 120.0)
    partial.write_text(yaml.safe_dump({"joints": {"J1": _entry(5), "J2": _entry(6)}}))
    data = merge_results(final, partial, {"J1": _entry(2)}, ["J1"], joints, HEAD, 7.0)
    assert data["wall_time_s"] == 120.0 and data["last_subset"] == {"joints": ["J1"], "wall_time_s": 7.0}
    assert data["joints"]["J1"]["G_syn_P"] == "2 uS" and set(data["joints"]) == set(joints)
    left = yaml.safe_load(partial.read_text())["joints"]
    assert set(left) == {"J2"}  # this run's joint leaves the partial file, the other's stays
    full = merge_results(final, partial, copy.deepcopy(data["joints"]), joints, joints, HEAD, 99.0)
    assert full["wall_time_s"] == 99.0 and "last_subset" not in full


def test_mapping_naming_a_device_as_its_urdf_is_refused_fast(tmp_path):
    """'body: /dev/zero' used to read without end (run under RLIMIT_AS so a regression fails)."""
    import resource
    import subprocess
    import sys

    (tmp_path / "m.yaml").write_text("body: /dev/zero\nimport: gen/params.yaml\n")
    os_fifo = tmp_path / "fifo.urdf"
    import os

    os.mkfifo(os_fifo)
    (tmp_path / "f.yaml").write_text("body: fifo.urdf\nimport: gen/params.yaml\n")

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    for name, words in (("m.yaml", "'/dev/zero' is a device"), ("f.yaml", "'fifo.urdf' is a FIFO")):
        t0 = time.perf_counter()
        res = subprocess.run(
            [
                sys.executable,
                "-m",
                "sns_compiler.cli",
                "design",
                "posture",
                "--body",
                str(tmp_path / name),
                "--figures",
                str(tmp_path / "fig"),
            ],
            capture_output=True,
            text=True,
            timeout=60,
            preexec_fn=limit,
            cwd=ROOT,
        )
        assert res.returncode == 2 and words in res.stderr and f"{name}:1:7" in res.stderr, res.stderr
        assert "Traceback" not in res.stderr and time.perf_counter() - t0 < 30
