"""Inputs that used to crash, leak or be misread (issue 11, items 5, 6, 7 and 9), at the command line.

Every case runs ``sns`` in a subprocess and must exit with the documented code, print
``file:line:col`` (or the flag) with what was found and expected, and never a traceback.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SYN = "synapse_types:\n  s: {g_max: 0.1 uS, dE: 100 mV}\n"


def sns(*args: str, cwd: Path = ROOT, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sns_compiler.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def err(res: subprocess.CompletedProcess, code: int = 2) -> str:
    assert res.returncode == code, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr
    return res.stderr


def write(d: Path, name: str, text: str) -> Path:
    p = d / name
    p.write_text(text)
    return p


# --- item 5: YAML values -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("!!int step", ("x.yaml:3:10", "'step' is not an integer")),
        ("!!float abc", ("x.yaml:3:10", "'abc' is not a number")),
        ("!!bool maybe", ("x.yaml:3:10", "'maybe' is not a boolean")),
        ("9" * 5000, ("x.yaml:3:10", "5000 digits is too long")),
        ("!!null x", ("x.yaml:3:10", "is not null")),
        ("!!timestamp 2001-01-01", ("x.yaml:3:10", "is not allowed")),
    ],
    ids=["int-step", "float-abc", "bool-maybe", "5000-digits", "null-x", "timestamp"],
)
def test_bad_scalar_tags(tmp_path, value, words):
    p = write(tmp_path, "x.yaml", f"version: 1\nneurons:\n  a: {{C: {value}}}\n")
    e = err(sns("validate", str(p)))
    for w in words:
        assert w in e, e


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("neurons:\n  a: {count: '5'}\n", ("x.yaml:3:14", "count", "found '5'", "an integer")),
        ("neurons:\n  a: {count: 1:00}\n", ("x.yaml:3:14", "found '1:00'", "an integer")),
        ("neurons:\n  .inf: {}\n", ("x.yaml:3:3", "mapping key inf is not a name", "quote it")),
        (
            "neurons:\n  1.5: {}\n",
            (
                "x.yaml:3:3",
                "is not a name",
            ),
        ),
    ],
    ids=["count-string", "count-sexagesimal", "inf-key", "float-key"],
)
def test_accepted_but_wrong_values_are_refused(tmp_path, body, words):
    p = write(tmp_path, "x.yaml", "version: 1\n" + body)
    e = err(sns("validate", str(p)))
    for w in words:
        assert w in e, e


@pytest.mark.parametrize("version", ["true", "1.0", "'1'", "0x1 + 0"])
def test_version_must_be_the_integer_1(tmp_path, version):
    p = write(tmp_path, "v.yaml", f"version: {version}\n")
    e = err(sns("validate", str(p)))
    assert "v.yaml:1:10: 'version'" in e, e


def test_yaml_1_2_core_scalars_are_strings_not_surprises(tmp_path):
    """'on', 'yes', '1:00' are strings; '0x10' and '1e-3' numbers (YAML 1.2 core schema)."""
    from sns_compiler.yamlio import parse_yaml

    data, _ = parse_yaml("a: yes\nb: on\nc: 1:00\nd: 0x10\ne: 1e-3\nf: 0o17\ng: 1_000\nh: ~\ni: True\n", "f")
    assert data == {
        "a": "yes",
        "b": "on",
        "c": "1:00",
        "d": 16,
        "e": 0.001,
        "f": 15,
        "g": "1_000",
        "h": None,
        "i": True,
    }


def test_500_nested_brackets(tmp_path):
    p = write(tmp_path, "n.yaml", "version: 1\ndoc: " + "[" * 500 + "\n")
    assert "n.yaml:2:" in err(sns("validate", str(p)))


# --- item 5: paths and imports --------------------------------------------------------------
def test_import_symlink_loop_nul_and_long_path(tmp_path):
    (tmp_path / "loop.yaml").symlink_to(tmp_path / "loop.yaml")
    p = write(
        tmp_path,
        "i.yaml",
        'version: 1\nimports: ["loop.yaml", "a\\0b.yaml", "' + "d/" * 2500 + 'x.yaml", "."]\n',
    )
    e = err(sns("validate", str(p)))
    assert "i.yaml:2:11: imported file 'loop.yaml' is a symlink loop" in e
    assert "i.yaml:2:24: imported file path: the path contains a NUL character" in e
    assert "i.yaml:2:37: imported file path: the path is 5006 characters long" in e
    assert ": imported file '.' is a directory, not a regular file" in e and "i.yaml:2:5047" in e
    assert "4 errors" in e


def test_import_dot_has_a_position(tmp_path):
    p = write(tmp_path, "d.yaml", "version: 1\nimports: ['.']\n")
    e = err(sns("validate", str(p)))
    assert e.startswith(f"{p}:2:11: imported file '.' is a directory"), e


# --- item 5: connection patterns ------------------------------------------------------------
def _pattern_net(tmp_path: Path, pattern: str, count: int = 3) -> Path:
    return write(
        tmp_path,
        "p.yaml",
        f"version: 1\n{SYN}neurons:\n  a: {{count: {count}}}\nsynapses:\n"
        f"  - {{from: a, to: a, type: s, pattern: {pattern}}}\n",
    )


@pytest.mark.parametrize(
    ("pattern", "words"),
    [
        ("{pairs: [[0, 99999999999999999999999]]}", ("p.yaml:7:", "connection index out of range")),
        ("{random: {fan_in: 1, seed: -1}}", ("p.yaml:7:", "seed", "greater than or equal to 0")),
        ("{random: {fan_in: 1, seed: 1.5}}", ("p.yaml:7:", "seed")),
        ("{file: strings.npy}", ("p.yaml:7:", "does not hold numbers", "<U1")),
        ("{file: archive.npy}", ("p.yaml:7:", "cannot read connection file 'archive.npy' (an archive")),
        ("{file: text.csv}", ("p.yaml:7:", "cannot read connection file 'text.csv'")),
        ("{file: huge.csv}", ("p.yaml:7:", "connection index out of range")),
        ("{file: nan.npy}", ("p.yaml:7:", "must be integers")),
    ],
    ids=[
        "pairs-overflow",
        "seed-negative",
        "seed-float",
        "npy-strings",
        "npy-archive",
        "csv-text",
        "csv-huge",
        "npy-nan",
    ],
)
def test_bad_connection_patterns(tmp_path, pattern, words):
    np.save(tmp_path / "strings.npy", np.array([["a", "b"], ["c", "d"]]))
    with open(tmp_path / "archive.npy", "wb") as fh:
        np.savez(fh, a=np.zeros((2, 2)))
    (tmp_path / "text.csv").write_text("root:SECRET:x\nmore,secret\n")
    (tmp_path / "huge.csv").write_text("0,1e300\n")
    np.save(tmp_path / "nan.npy", np.array([[0.0, np.nan]]))
    e = err(sns("validate", str(_pattern_net(tmp_path, pattern))))
    for w in words:
        assert w in e, e
    assert "SECRET" not in e


# --- item 7: confinement, no leaked content, escaped control characters ---------------------
def test_imports_outside_the_tree_are_refused_and_never_quoted(tmp_path):
    secret_dir = tmp_path / "elsewhere"
    secret_dir.mkdir()
    (secret_dir / "shadow").write_text("root:SECRET_HASH:19000:0:99999:7:::\nbin:*:19000:0:99999:7:::\n")
    (secret_dir / "garbage").write_text("SECRET_A: [unclosed\n\tSECRET_B\n")
    net_dir = tmp_path / "net"
    net_dir.mkdir()
    p = write(net_dir, "s.yaml", 'version: 1\nimports: ["../elsewhere/shadow", "../elsewhere/garbage"]\n')
    e = err(sns("validate", str(p)))
    assert "s.yaml:2:11: imported file '../elsewhere/shadow' is outside the network's directory tree" in e
    assert "--allow-outside" in e
    e = err(sns("validate", str(p), "--allow-outside"))
    assert "SECRET" not in e
    assert "missing required key 'version'" in e and "YAML syntax error" in e
    # /etc/shadow itself (the reproducer), if it exists
    if Path("/etc/shadow").exists():
        q = write(net_dir, "e.yaml", 'version: 1\nimports: ["/etc/shadow"]\n')
        e = err(sns("validate", str(q)))
        assert "outside the network's directory tree" in e and "root:" not in e
        e = err(sns("validate", str(q), "--allow-outside"))
        assert "root:" not in e


def test_library_and_subdirectories_are_inside(tmp_path):
    sub = tmp_path / "parts"
    sub.mkdir()
    write(sub, "types.yaml", "version: 1\nneuron_types:\n  n: {C: 5 nF}\n")
    lib = ROOT / "networks" / "lib" / "cpg.yaml"
    p = write(
        tmp_path,
        "ok.yaml",
        f'version: 1\nimports: ["parts/types.yaml", "{lib}"]\nneurons:\n  a: {{type: n}}\n',
    )
    assert sns("validate", str(p)).returncode == 0


def test_data_files_outside_are_refused(tmp_path):
    (tmp_path / "out").mkdir()
    np.save(tmp_path / "out" / "c.npy", np.array([[0, 1]]))
    (tmp_path / "net").mkdir()
    p = write(
        tmp_path / "net",
        "d.yaml",
        f"version: 1\n{SYN}neurons:\n  a: {{count: 3}}\nsynapses:\n"
        "  - {from: a, to: a, type: s, pattern: {file: ../out/c.npy}}\n"
        "inputs:\n  i: {targets: [a]}\nstimuli:\n  - {input: i, kind: csv, file: /etc/hostname}\n",
    )
    e = err(sns("validate", str(p)))
    assert "d.yaml:7:" in e and "connection file '../out/c.npy' is outside" in e
    assert "d.yaml:11:" in e and "stimulus file '/etc/hostname' is outside" in e
    e = err(sns("validate", str(p), "--allow-outside"))
    assert "is outside" not in e and "stimulus" in e  # /etc/hostname is no stimulus CSV
    assert open("/etc/hostname").read().strip() not in e if Path("/etc/hostname").exists() else True


def test_control_characters_are_escaped(tmp_path):
    p = write(tmp_path, "esc.yaml", 'version: 1\nneurons:\n  a: {type: "x\\e[31mred\\e]0;title\\a\\u202e"}\n')
    e = err(sns("validate", str(p)))
    assert "\x1b" not in e and "\x07" not in e and "\u202e" not in e
    assert "x\\x1b[31mred\\x1b]0;title\\x07\\u202e" in e
    weird = tmp_path / "we\x1bird.yaml"
    weird.write_text("version: 1\nneurons: {a: {C: 5}}\n")
    e = err(sns("validate", str(weird)))
    assert "\x1b" not in e and "we\\x1bird.yaml:2:" in e


@pytest.mark.parametrize(
    "stim", ["d:sine:amplitude=1,period=0ms", "d:pulse:value=1,start=0ms,width=-1ms,period=-2ms"]
)
def test_stimulus_without_a_time_course_is_refused(tmp_path, stim):
    """A sine of period 0 divided by zero (a traceback found while hardening)."""
    p = write(tmp_path, "st.yaml", "version: 1\nneurons: {a: {}}\ninputs: {d: {targets: [a]}}\n")
    e = err(sns("run", str(p), "--duration", "10ms", "--stim", stim, "--out", str(tmp_path / "s.npz")))
    assert e.startswith("--stim:1:1:") and "must be" in e
    q = write(
        tmp_path,
        "st2.yaml",
        "version: 1\nneurons: {a: {}}\ninputs: {d: {targets: [a]}}\n"
        "stimuli:\n  - {input: d, kind: sine, amplitude: 1, period: 0 ms}\n",
    )
    assert "st2.yaml:5:50: 'period' must be > 0" in err(sns("validate", str(q)))


# --- item 9: --param errors at the command line ---------------------------------------------
@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("k=3", ("--param:1:3: parameter 'k' must be a voltage",)),
        ("k=3 qq", ("--param:1:5: unknown unit 'qq'",)),
        ("j=3 mV", ("--param:1:1: template", "has no parameter 'j'")),
        ("k=(1", ("--param:1:",)),
    ],
)
def test_param_errors_are_reported_at_the_command_line(tmp_path, param, words):
    p = write(tmp_path, "pp.yaml", "version: 1\nparams:\n  k: 1 mV\nneurons:\n  a: {E_r: '-60 mV + k'}\n")
    e = err(sns("validate", str(p), "--param", param))
    for w in words:
        assert w in e, e
    assert "pp.yaml:3" not in e


# --- item 6: non-finite state ---------------------------------------------------------------
def test_nan_stops_the_run_names_the_neuron_and_keeps_the_recording(tmp_path):
    p = write(
        tmp_path,
        "nan.yaml",
        "version: 1\nneurons:\n  quiet: {}\n  hot: {nap: {G_Na: '1e308 uS'}}\n"
        "inputs:\n  d: {targets: [quiet]}\nstimuli:\n  - {input: d, kind: constant, value: 1}\n",
    )
    out = tmp_path / "nan.npz"
    res = sns("run", str(p), "--duration", "50ms", "--out", str(out))
    e = err(res, 3)
    assert "neuron 'hot'" in e and "t = 0.1 ms" in e and "nan" in e
    assert "non-finite" in res.stdout
    z = np.load(out)
    assert not bool(z["complete"]) and "hot" in str(z["nonfinite"])
    assert np.isfinite(z["V"]).all() and z["V"].shape[0] == 1
    # and it plots (a recording up to the failure is a recording)
    assert sns("plot", str(out), "--out", str(tmp_path / "nan.png")).returncode == 0


def test_nan_later_in_a_run_keeps_every_finite_row():
    from sns_compiler import Simulator, compile_file

    net = compile_file(ROOT / "networks" / "examples" / "transmission.yaml")
    sim = Simulator(net)
    rec0 = sim.run(30.0, chunk_steps=7)
    assert rec0.complete and not rec0.nonfinite
    sim.reset()
    sim.run(12.3, chunk_steps=7)
    sim.I_ext[1] = np.inf  # a blow-up at step 124, in the middle of a chunk
    rec = sim.run(10.0, chunk_steps=7, record_every=2)
    assert not rec.complete and "became" in rec.nonfinite and "t = 12.4 ms" in rec.nonfinite
    assert np.isfinite(rec.V).all()


def test_large_but_finite_g_na_runs(tmp_path):
    """G_Na = 1e300 uS (the issue's example): the exponential-Euler step stays finite here; if a
    kernel ever produces NaN from it, the run must say so (exit 3), never exit 0 with NaN."""
    p = write(tmp_path, "big.yaml", "version: 1\nneurons:\n  hot: {nap: {G_Na: '1e300 uS'}}\n")
    out = tmp_path / "big.npz"
    res = sns("run", str(p), "--duration", "20ms", "--out", str(out))
    z = np.load(out)
    if res.returncode == 0:
        assert np.isfinite(z["V"]).all() and bool(z["complete"])
    else:
        assert res.returncode == 3 and "hot" in res.stderr


def test_exit_codes_are_documented():
    text = " ".join(sns("run", "--help").stdout.split())
    assert "3 the state became NaN or infinite" in text and "130 interrupted" in text
    doc = (ROOT / "docs" / "language.md").read_text()
    assert "## Limits" in doc and "SNS_MAX_RECORD_BYTES" in doc and "--allow-outside" in doc
    assert "Exit codes: 0 success; 2 bad input" in doc


def test_odd_run_flags(tmp_path):
    hc = str(ROOT / "networks" / "examples" / "half_center.yaml")
    out = str(tmp_path / "x.npz")
    res = sns("run", hc, "--duration", "1s", "--record-every", "99999999999999999999", "--out", out)
    assert res.returncode == 0 and "Traceback" not in res.stderr and np.load(out)["V"].shape[0] == 1
    e = err(sns("run", hc, "--duration", "1s", "--record", "[", "--out", out))
    assert e.startswith("--record: record pattern '[' matches no neuron")


def test_planning_errors_point_at_the_flag(tmp_path):
    hc = str(ROOT / "networks" / "examples" / "half_center.yaml")
    e = err(sns("run", hc, "--duration", "1s", "--dt", "1e-30ms", "--out", str(tmp_path / "x.npz")))
    assert e.startswith("--dt: a run of 1000 ms at dt = 1e-30 ms")
    e = err(sns("run", hc, "--duration", "1e6s", "--out", str(tmp_path / "x.npz")))
    assert e.startswith("--duration: recording 2 neurons")
    e = err(sns("run", hc, "--duration", "\x1b[31m1s", "--out", str(tmp_path / "x.npz")))
    assert "\x1b" not in e
