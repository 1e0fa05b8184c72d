"""Output files (issue 11, item 1): every writer goes through sns_compiler.fileio.

CLI-level reproducers of the issue (``--out /dev/null``, a directory, ``""``, ``a.npz/x``,
``/proc/x``, a missing directory, a file-size limit, SIGTERM at the final save, SIGKILL leftovers)
and unit tests of the writer's guarantees (umask, kept permissions, symlinks, held signals,
temporary removed on any exception, stale temporaries cleaned).
"""

from __future__ import annotations

import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import fileio
from sns_compiler.errors import SNSError

ROOT = Path(__file__).resolve().parents[1]
HC = str(ROOT / "networks/examples/half_center.yaml")
TR = str(ROOT / "networks/examples/transmission.yaml")


def sns(*args: str, timeout: float = 120, preexec=None, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sns_compiler.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=preexec,
        env=env,
        cwd=ROOT,
    )


def _clean(res: subprocess.CompletedProcess, code: int = 2) -> str:
    assert res.returncode == code, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr
    return res.stderr


def _temps(d: Path) -> list[str]:
    return [p.name for p in d.iterdir() if fileio.TEMP_TAG in p.name]


@pytest.mark.parametrize("dev", ["/dev/null", "/dev/full"])
def test_run_out_device_is_refused_and_the_device_stays(dev):
    before = os.stat(dev)
    err = _clean(sns("run", HC, "--duration", "1s", "--out", dev))
    assert "--out" in err and "system path" in err
    after = os.stat(dev)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert stat.S_IMODE(after.st_mode) == stat.S_IMODE(before.st_mode)


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda d: str(d), "is a directory"),
        (lambda d: "", "the path is empty"),
        (lambda d: str(d / "a.npz" / "x"), "not a directory"),
        (lambda d: "/proc/x", "system path"),
        (lambda d: str(d / "nonexistentdir" / "r.npz"), "does not exist"),
        (lambda d: str(d / "fifo"), "a FIFO"),
        (lambda d: str(d) + "/", "names a directory"),
        (lambda d: str(d / ("x" * 300)), "longer than 255"),
        (lambda d: "a\x00b.npz", None),
    ],
    ids=["directory", "empty", "under-a-file", "proc", "missing-dir", "fifo", "slash", "long", "nul"],
)
def test_run_out_bad_paths(tmp_path, make, words):
    (tmp_path / "a.npz").write_bytes(b"keep")
    os.mkfifo(tmp_path / "fifo")
    target = make(tmp_path)
    if "\x00" in target:  # a NUL cannot pass through argv: the API refuses it
        with pytest.raises(SNSError, match="NUL"):
            fileio.check_output(target, "--out")
        return
    t0 = time.perf_counter()
    err = _clean(sns("run", TR, "--duration", "10ms", "--out", target))
    assert time.perf_counter() - t0 < 30
    assert err.startswith("--out:") and words in err, err
    assert (tmp_path / "a.npz").read_bytes() == b"keep"
    assert not (tmp_path / "nonexistentdir").exists()
    assert _temps(tmp_path) == []


def test_compile_and_graph_and_schema_refuse_devices(tmp_path):
    for args in (
        ["compile", HC, "-o", "/dev/null"],
        ["graph", HC, "--out", str(tmp_path)],
        ["schema", "--out", str(tmp_path)],
    ):
        _clean(sns(*args))


def test_plot_missing_directory_is_an_error_not_mkdir(tmp_path):
    rec = tmp_path / "r.npz"
    _clean(sns("run", TR, "--duration", "20ms", "--out", str(rec)), 0)
    err = _clean(sns("plot", str(rec), "--out", "/nonexistentdir_sns_test/p.png"))
    assert "does not exist" in err
    assert not Path("/nonexistentdir_sns_test").exists()
    err = _clean(sns("plot", str(rec), "--out", str(tmp_path / "p.xyz")))
    assert "unknown image format '.xyz'" in err
    assert not (tmp_path / "p.xyz").exists()


def test_plot_truncated_or_foreign_recording(tmp_path):
    rec = tmp_path / "r.npz"
    _clean(sns("run", TR, "--duration", "20ms", "--out", str(rec)), 0)
    blob = rec.read_bytes()
    bad = tmp_path / "t.npz"
    for data in (blob[: len(blob) // 2], b"", b"PK\x03\x04junk", blob[:-10]):
        bad.write_bytes(data)
        err = _clean(sns("plot", str(bad), "--out", str(tmp_path / "p.png")))
        assert str(bad) in err
    np.savez(bad, t=np.zeros(3), names=np.array(["a"]), V=np.zeros((2, 1)))
    assert "shape" in _clean(sns("plot", str(bad), "--out", str(tmp_path / "p.png")))


def _fsize(limit: int):
    def set_limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return set_limit


def test_schema_out_under_a_file_size_limit_keeps_the_existing_file(tmp_path):
    out = tmp_path / "s.json"
    out.write_text("precious\n")
    err = _clean(sns("schema", "--out", str(out), preexec=_fsize(4096)))
    assert "file-size limit" in err and "left unchanged" in err
    assert out.read_text() == "precious\n"
    assert _temps(tmp_path) == []


def test_run_out_under_a_file_size_limit_keeps_the_existing_file(tmp_path):
    out = tmp_path / "r.npz"
    out.write_bytes(b"old recording")
    err = _clean(sns("run", TR, "--duration", "1s", "--out", str(out), preexec=_fsize(20000)))
    assert "file-size limit" in err
    assert out.read_bytes() == b"old recording"
    assert _temps(tmp_path) == []


def test_full_disk_is_an_error_and_keeps_the_existing_file(tmp_path):
    import errno

    out = tmp_path / "r.npz"
    out.write_bytes(b"old")

    def full(fh):
        fh.write(b"some")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(SNSError, match="the disk is full; the existing file is left unchanged"):
        fileio.atomic_write_with(out, full, "--out")
    assert out.read_bytes() == b"old" and _temps(tmp_path) == []


def test_new_file_honours_the_umask_and_a_replaced_file_keeps_its_mode(tmp_path):
    old = os.umask(0o027)
    try:
        p = fileio.atomic_write_text(tmp_path / "new.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o640
    q = tmp_path / "kept.txt"
    q.write_text("a")
    os.chmod(q, 0o604)
    fileio.atomic_write_text(q, "b")
    assert stat.S_IMODE(os.stat(q).st_mode) == 0o604 and q.read_text() == "b"


def test_symlink_is_followed_and_kept(tmp_path):
    target = tmp_path / "real.npz"
    target.write_bytes(b"old")
    link = tmp_path / "link.npz"
    link.symlink_to(target)
    _clean(sns("run", TR, "--duration", "10ms", "--out", str(link)), 0)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert np.load(target)["V"].shape[1] == 2
    dev = tmp_path / "devlink"
    dev.symlink_to("/dev/null")
    assert "system path" in _clean(sns("run", TR, "--duration", "10ms", "--out", str(dev)))


def test_temporary_removed_on_any_exception(tmp_path):
    out = tmp_path / "f.bin"
    out.write_bytes(b"old")

    def boom(fh):
        fh.write(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        fileio.atomic_write_with(out, boom)
    assert out.read_bytes() == b"old" and _temps(tmp_path) == []

    def oops(fh):
        fh.write(b"x")
        raise ValueError("writer failed")

    with pytest.raises(ValueError):
        fileio.atomic_write_with(out, oops)
    assert out.read_bytes() == b"old" and _temps(tmp_path) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_during_the_write_is_held_until_the_file_is_complete(tmp_path, sig):
    out = tmp_path / "f.bin"
    seen = []
    prev = signal.signal(
        signal.SIGTERM, lambda s, f: seen.append(s) or (_ for _ in ()).throw(KeyboardInterrupt)
    )

    def writer(fh):
        fh.write(b"a" * 1000)
        os.kill(os.getpid(), sig)
        time.sleep(0.05)
        fh.write(b"b" * 1000)

    try:
        with pytest.raises(KeyboardInterrupt):
            fileio.atomic_write_with(out, writer)
    finally:
        signal.signal(signal.SIGTERM, prev)
    assert out.read_bytes() == b"a" * 1000 + b"b" * 1000
    assert _temps(tmp_path) == []


def test_stale_temporary_of_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    out = tmp_path / "r.npz"
    # a writer killed with SIGKILL in the middle of its temporary
    code = (
        "import os, sys, numpy as np\n"
        "from sns_compiler import fileio\n"
        "def w(fh):\n"
        "    fh.write(b'x' * (8 << 20)); fh.flush(); print('writing', flush=True); os.kill(os.getpid(), 9)\n"
        "fileio.atomic_write_with(sys.argv[1], w)\n"
    )
    res = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == -signal.SIGKILL and "writing" in res.stdout
    left = _temps(tmp_path)
    assert len(left) == 1 and left[0].startswith(".r.npz.sns-tmp-")
    alive = tmp_path / f".r.npz{fileio.TEMP_TAG}{os.getpid()}-live"
    alive.write_bytes(b"a live writer's temporary (ours) is not touched")
    fileio.atomic_savez(out, {"a": np.arange(3)})
    assert _temps(tmp_path) == [alive.name]
    assert list(np.load(out)["a"]) == [0, 1, 2]


def test_sigterm_during_a_run_keeps_the_partial_recording(tmp_path):
    out = tmp_path / "long.npz"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sns_compiler.cli",
            "run",
            HC,
            "--duration",
            "100000s",
            "--record-every",
            "10000",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    time.sleep(3.0)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr and "partial recording saved" in stdout
    z = np.load(out)
    assert not bool(z["complete"]) and z["V"].shape[0] > 1
    assert _temps(tmp_path) == []


def test_every_writer_goes_through_fileio():
    """No module writes files by itself (open(..., 'w'), write_text, savefig, np.save*), except
    the body package, which the lead moves to fileio, and testing.py's temporary harness file."""
    import re

    pattern = re.compile(
        r"\.write_text\(|\.write_bytes\(|\.savefig\(|np\.savez?\(|open\([^)]*['\"][wa]b?['\"]"
    )
    allowed = {"fileio.py", "testing.py"}
    offenders = []
    for path in sorted((ROOT / "sns_compiler").rglob("*.py")):
        if "body" in path.parts or path.name in allowed:
            continue
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line) and "fh.savefig" not in line and "np.savez(fh" not in line:
                offenders.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


@pytest.mark.parametrize(
    "args",
    [
        ["lib", "figures", "--out", "/dev/null"],
        ["design", "posture", "--figures", "/dev/null", "--out", "TMP/params.yaml"],
    ],
    ids=["lib-figures", "design-figures"],
)
def test_output_directories_that_are_not_directories(tmp_path, args):
    """A file or a system path given as an output directory is refused before anything is
    written (the design stage's own output, posture.yaml beside --out, included)."""
    f = tmp_path / "plain"
    f.write_text("keep")
    args = [a.replace("TMP", str(tmp_path)) for a in args]
    for target in ("/dev/null", str(f)):
        err = _clean(sns(*[target if a == "/dev/null" else a for a in args]))
        assert "system path" in err or "exists and is not a directory" in err, err
    assert f.read_text() == "keep"
    assert not (tmp_path / "posture.yaml").exists()
