"""PyBullet is imported without its build banner (sns_compiler.body.engine)."""

from __future__ import annotations

import subprocess
import sys


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_body_modules_print_no_pybullet_banner() -> None:
    raw = _run("import pybullet")
    assert raw.returncode == 0, raw.stderr
    # the control: this PyBullet does print its banner on a plain import (to stdout or stderr)
    assert "pybullet build time" in raw.stdout + raw.stderr
    quiet = _run("import sns_compiler.body.world, sns_compiler.body.closed_loop; print('after')")
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == "after\n" and quiet.stderr == ""


def test_output_after_the_import_is_kept() -> None:
    """Descriptors 1 and 2 are restored: C-level and Python writes after the import arrive."""
    code = ("import os, sys\nfrom sns_compiler.body.engine import pb\n"
            "os.write(1, b'fd1\\n'); os.write(2, b'fd2\\n'); print('py', flush=True)\n"
            "print('err', file=sys.stderr)\n")
    r = _run(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "fd1\npy\n" and r.stderr == "fd2\nerr\n"
