"""A normal (non-editable) install works from any directory (issue 10, point 1).

The wheel is built from a copy of the source tree (so the checkout gets no build/ directory),
installed with ``--no-deps`` into a fresh venv that sees this environment's site-packages
through a ``.pth`` line (no download of numba or pybullet; the editable install's finder is not
loaded that way, so ``sns_compiler`` comes from the wheel), and run from an empty temporary
directory: ``sns --version``, ``sns lib``, ``sns validate`` of a library template and of the
shipped walking network with ``--body simroach2``, and a 0.2 s closed-loop ``sns walk``.
"""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ["sns_compiler", "networks/lib", "networks/simroach2", "bodies/simroach2", "setup.py",
           "pyproject.toml", "MANIFEST.in", "README.md"]

pytestmark = pytest.mark.slow


def _run(cmd: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The ``bin`` directory of a venv with the wheel installed."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    for rel in SOURCES:
        s, d = ROOT / rel, src / rel
        if s.is_dir():
            shutil.copytree(s, d, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "bench"))
        else:
            d.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(s, d)
    res = _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", ".", "-w", str(tmp / "dist")], src)
    if res.returncode != 0 and "Could not find a version" in res.stderr + res.stdout:
        pytest.skip("no setuptools>=77 reachable for the isolated build")
    assert res.returncode == 0, res.stderr[-3000:]
    (wheel,) = (tmp / "dist").glob("sns_compiler-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for shipped in ("sns_compiler/data/networks/lib/cpg.yaml",
                    "sns_compiler/data/networks/simroach2/generated/gains.yaml",
                    "sns_compiler/data/bodies/simroach2/simroach2.urdf",
                    "sns_compiler/data/bodies/simroach2/generated/params.yaml"):
        assert shipped in names
    venv = tmp / "venv"
    assert _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp).returncode == 0
    (purelib,) = venv.glob("lib/python*/site-packages")
    (purelib / "_sns_test_deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    res = _run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "-q",
                "--no-deps", str(wheel)], tmp)
    if res.returncode != 0 and "no such option: --python" in res.stderr:
        pytest.skip("pip too old for --python")
    assert res.returncode == 0, res.stderr[-3000:]
    return venv / "bin"


def test_installed_package_runs_from_anywhere(installed, tmp_path):
    work = tmp_path / "elsewhere"
    work.mkdir()
    py = str(installed / "python")
    where = _run([py, "-c", "import sns_compiler, sns_compiler.resources as r; "
                  "print(sns_compiler.__file__); print(r.data_root())"], work)
    assert where.returncode == 0, where.stderr
    pkg_file, data_root = where.stdout.split()
    assert str(installed.parent) in pkg_file and str(ROOT) not in pkg_file  # the wheel, not the checkout
    assert data_root.endswith("sns_compiler/data")
    sns = str(installed / "sns")
    res = _run([sns, "--version"], work)
    assert res.returncode == 0 and res.stdout.startswith("sns-compiler 0.1.0")
    res = _run([sns, "lib"], work)
    assert res.returncode == 0, res.stderr
    assert "half_center  [cpg.yaml]" in res.stdout and "pi_controller" in res.stdout
    res = _run([sns, "lib", "half_center", "--wrap", "--out", "hc.yaml"], work)
    assert res.returncode == 0, res.stderr
    res = _run([sns, "validate", "hc.yaml"], work)
    assert res.returncode == 0 and res.stdout.startswith("hc.yaml: ok ("), res.stdout + res.stderr
    walking = Path(data_root) / "networks" / "simroach2" / "simroach2.yaml"
    res = _run([sns, "validate", str(walking), "--body", "simroach2"], work)
    assert res.returncode == 0, res.stderr
    assert "neuron names bind to the network" in res.stdout
    res = _run([sns, "walk", "--duration", "0.2s", "--no-video", "--out", "walk", "--record", "leg_L1.*"],
               work, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    assert (work / "walk" / "walk.npz").is_file() and (work / "walk" / "gait.png").is_file()
    res = _run([py, "-c", "from sns_compiler.recording import Recording as R; r = R.load('walk/walk.npz');"
                " print(len(r.t), r.t[-1], r.has_body, len(r.names))"], work)
    n, t_end, body, traces = res.stdout.split()
    assert (int(n), float(t_end), body) == (201, 200.0, "True") and int(traces) > 0  # 1 ms samples, ms


def test_design_runs_do_not_write_into_the_installed_package(installed, tmp_path):
    """Without --out, `sns design` writes beside the body's mapping: in a normal install that is
    the package itself, so the run is refused (exit 2, nothing written) until --out is given."""
    work = tmp_path / "elsewhere"
    work.mkdir()
    sns = str(installed / "sns")
    res = _run([sns, "design", "posture", "--body", "simroach2"], work)
    assert res.returncode == 2, res.stdout + res.stderr
    assert "part of the installed package" in res.stderr and "--out PATH" in res.stderr
    assert "Traceback" not in res.stderr
    res = _run([sns, "design", "posture", "--body", "simroach2", "--out", "gen/params.yaml",
                "--figures", "figs"], work, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    assert (work / "gen" / "posture.yaml").is_file()
