"""A .snsc is untrusted input to the numba kernel (issue 11, item 2).

Every array and every metadata field is tampered with; the tampered file is re-sealed with a valid
checksum so that the structural checks themselves are tested (the checksum would catch it first
otherwise), and each must be refused with one SNSError. Unsealed tampering must fail the checksum.
Truncated, bit-flipped, empty, foreign and zip-bombed files are one error too, at the command line
with exit 2 and no traceback.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import Simulator, compile_file
from sns_compiler.compiler import _ARRAYS, FORMAT_VERSION, CompiledNetwork, _checksum
from sns_compiler.errors import SNSError

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "tests" / "hardening" / "tamper_net.yaml"


@pytest.fixture(scope="module")
def snsc(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("snsc") / "net.snsc"
    compile_file(NET).save(path)
    return path


def _raw(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(bytes(data.pop("meta")).decode())
    return data, meta


def _seal(path: Path, data: dict[str, np.ndarray], meta: dict, reseal: bool = True) -> None:
    meta = dict(meta)
    if reseal:
        meta.pop("checksum", None)
        meta["checksum"] = _checksum(data, meta)
    arrays = dict(data)
    arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _refused(path: Path, *words: str) -> str:
    with pytest.raises(SNSError) as info:
        CompiledNetwork.load(path)
    text = str(info.value)
    assert len(info.value.diagnostics) == 1
    for w in words:
        assert w in text, text
    return text


def test_untampered_resealed_file_loads_and_runs_identically(snsc, tmp_path):
    """The control: re-sealing an unmodified file is accepted (so the tamper cases below fail
    because of the tampering, not because of the re-sealing)."""
    data, meta = _raw(snsc)
    out = tmp_path / "same.snsc"
    _seal(out, data, meta)
    a, b = CompiledNetwork.load(snsc), CompiledNetwork.load(out)
    ra = Simulator(a).run(50.0)
    rb = Simulator(b).run(50.0)
    assert np.array_equal(ra.V, rb.V)
    assert a.meta == b.meta


def _n(data):
    return len(data["names"])


# (array, description, mutation) — every mutation leaves a file the kernel must not see
MUTATIONS = {
    "nrn": [
        ("dtype", lambda d: d["nrn"].astype(np.float32)),
        ("shape", lambda d: d["nrn"][:, :-1]),
        ("nan", lambda d: _set(d["nrn"], (1, 0), np.nan)),
        ("C <= 0", lambda d: _set(d["nrn"], (0, 1), 0.0)),
        ("G_m <= 0", lambda d: _set(d["nrn"], (1, 1), -1.0)),
    ],
    "E_r": [("shape", lambda d: d["E_r"][:-1]), ("inf", lambda d: _set(d["E_r"], 0, np.inf))],
    "V0": [("dtype", lambda d: d["V0"].astype(np.int64)), ("nan", lambda d: _set(d["V0"], 0, np.nan))],
    "R": [("shape", lambda d: d["R"][None, :]), ("nan", lambda d: _set(d["R"], 2, np.nan))],
    "cls_pre": [
        ("dtype", lambda d: d["cls_pre"].astype(np.int64)),
        ("index = N", lambda d: _set(d["cls_pre"], 0, _n(d))),
        ("index < 0", lambda d: _set(d["cls_pre"], 0, -1)),
    ],
    "cls_par": [("shape", lambda d: d["cls_par"][:1]), ("nan", lambda d: _set(d["cls_par"], (1, 0), np.nan))],
    "indptr": [
        ("dtype", lambda d: d["indptr"].astype(np.int32)),
        ("shape", lambda d: d["indptr"][:-1]),
        ("not monotone", lambda d: _swap(d["indptr"])),
        ("end != S", lambda d: _set(d["indptr"], -1, d["indptr"][-1] + 5)),
        ("start != 0", lambda d: _set(d["indptr"], 0, 1)),
    ],
    "syn_cls": [
        ("dtype", lambda d: d["syn_cls"].astype(np.float64)),
        ("index = n_cls", lambda d: _set(d["syn_cls"], 0, len(d["cls_pre"]))),
        ("index < 0", lambda d: _set(d["syn_cls"], 1, -3)),
    ],
    "syn_w": [
        ("shape", lambda d: d["syn_w"][:, :-1]),
        ("float32 without compact", lambda d: d["syn_w"].astype(np.float32)),
        ("nan", lambda d: _set(d["syn_w"], (0, 0), np.nan)),
    ],
    "syn_pre": [
        ("index = N", lambda d: _set(d["syn_pre"], 0, _n(d))),
        ("inconsistent with classes", lambda d: _set(d["syn_pre"], 0, (d["syn_pre"][0] + 1) % _n(d))),
        ("shape", lambda d: d["syn_pre"][:-1]),
    ],
    "nap_idx": [
        ("index = N", lambda d: _set(d["nap_idx"], 0, _n(d))),
        ("duplicate", lambda d: _set(d["nap_idx"], 1, d["nap_idx"][0])),
        ("dtype", lambda d: d["nap_idx"].astype(np.uint8)),
    ],
    "nap_par": [
        ("shape", lambda d: d["nap_par"][:8]),
        ("nan", lambda d: _set(d["nap_par"], (0, 0), np.nan)),
        ("tau_h_max <= 0", lambda d: _set(d["nap_par"], (8, 0), 0.0)),
    ],
    "ch_ptr": [
        ("end != len(ch_idx)", lambda d: _set(d["ch_ptr"], -1, d["ch_ptr"][-1] + 1)),
        ("shape", lambda d: np.concatenate([d["ch_ptr"], d["ch_ptr"][-1:]])),
    ],
    "ch_idx": [
        ("index = N", lambda d: _set(d["ch_idx"], 0, _n(d))),
        ("index < 0", lambda d: _set(d["ch_idx"], 0, -1)),
        ("dtype", lambda d: d["ch_idx"].astype(np.float64)),
    ],
    "ch_scale": [("nan", lambda d: _set(d["ch_scale"], 0, np.nan)), ("shape", lambda d: d["ch_scale"][:0])],
    "names": [
        ("duplicate", lambda d: _set(d["names"], 1, d["names"][0])),
        ("not strings", lambda d: np.arange(len(d["names"]))),
        ("empty", lambda d: d["names"][:0]),
    ],
    "input_names": [("not strings", lambda d: np.arange(len(d["input_names"])))],
}


def _set(a: np.ndarray, idx, value) -> np.ndarray:
    a = a.copy()
    a[idx] = value
    return a


def _swap(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    k = int(np.flatnonzero(np.diff(a) > 0)[0])
    a[k], a[k + 1] = a[k + 1], a[k]
    return a


def test_every_array_has_mutations():
    assert set(MUTATIONS) == {*_ARRAYS, "names", "input_names"}


CASES = [
    pytest.param(k, label, fn, id=f"{k}-{label}") for k, items in MUTATIONS.items() for label, fn in items
]


@pytest.mark.parametrize(("key", "label", "mutate"), CASES)
def test_tampered_array_is_refused(snsc, tmp_path, key, label, mutate):
    data, meta = _raw(snsc)
    changed = mutate(data)
    same = changed.shape == data[key].shape and changed.dtype == data[key].dtype
    assert not (same and changed.tobytes() == data[key].tobytes()), "the mutation changed nothing"
    data[key] = changed
    out = tmp_path / "t.snsc"
    _seal(out, data, meta)
    _refused(out, "corrupted compiled network")


@pytest.mark.parametrize("key", [*_ARRAYS, "names", "input_names"])
def test_in_range_change_fails_the_checksum(snsc, tmp_path, key):
    """A change the structural checks cannot see (an in-range index, another finite number)."""
    data, meta = _raw(snsc)
    a = data[key].copy()
    if a.dtype.kind == "U":
        a = np.array([a[0] + "x", *a[1:]])
    elif a.dtype.kind == "f":
        a.flat[0] = a.flat[0] + 1.0
    else:
        a.flat[-1] = a.flat[-1] if a.size == 0 else (a.flat[-1] ^ 1)
    data[key] = a
    out = tmp_path / "c.snsc"
    _seal(out, data, meta, reseal=False)
    _refused(out, "checksum mismatch")


def _meta_cases():
    wrong = {
        "format_version": [FORMAT_VERSION + 1, "2", True, 1.0],
        "sources": [["a"], {"a": 1}, "x"],
        "params": [{"k": 1.5}, []],
        "record": ["hc.*", [1]],
        "stimuli": [
            {"input": "drive"},
            [{"input": "nope", "kind": "step"}],
            [{"input": "drive", "kind": "laser"}],
            [{"input": "drive", "kind": "step", "value": [1]}],
            [{"input": "drive", "kind": "sine", "amplitude": 1.0, "period": 0.0}],
        ],
        "dt": [0, -0.1, "0.1", [0.1]],
        "duration": [-1.0, "1 s"],
        "instances": [
            {"hc": {"template": "x", "first": 0, "stop": 99, "loc": "f"}},
            {"hc": {"template": "x", "first": "0", "stop": 2, "loc": "f"}},
            [],
        ],
        "syn_type_names": [[1, 2], "exc"],
        "compact": ["yes", 1],
    }
    return [pytest.param(k, v, id=f"{k}={json.dumps(v)[:30]}") for k, vals in wrong.items() for v in vals]


def test_every_meta_field_is_covered(snsc):
    _, meta = _raw(snsc)
    keys = {p.values[0] for p in _meta_cases()}
    assert keys == set(meta) - {"checksum"}


@pytest.mark.parametrize(("key", "value"), _meta_cases())
def test_tampered_metadata_is_refused(snsc, tmp_path, key, value):
    data, meta = _raw(snsc)
    meta[key] = value
    out = tmp_path / "m.snsc"
    _seal(out, data, meta)
    _refused(out)


@pytest.mark.parametrize("key", ["sources", "dt", "compact", "instances"])
def test_missing_or_extra_metadata_is_refused(snsc, tmp_path, key):
    data, meta = _raw(snsc)
    del meta[key]
    out = tmp_path / "m.snsc"
    _seal(out, data, meta)
    _refused(out)
    data, meta = _raw(snsc)
    meta["surprise_" + key] = 1
    _seal(out, data, meta)
    _refused(out)


def test_missing_and_extra_arrays_are_refused(snsc, tmp_path):
    data, meta = _raw(snsc)
    out = tmp_path / "a.snsc"
    extra = dict(data, evil=np.zeros(3))
    _seal(out, extra, meta)
    _refused(out, "unknown array")
    del data["indptr"]
    _seal(out, data, meta)
    _refused(out, "missing indptr")


def test_metadata_not_json(snsc, tmp_path):
    data, _ = _raw(snsc)
    out = tmp_path / "j.snsc"
    for blob in (b"{not json", b"[1, 2]", b'{"format_version": NaN}', b"\xff\xfe"):
        arrays = dict(data, meta=np.frombuffer(blob, dtype=np.uint8))
        with open(out, "wb") as fh:
            np.savez(fh, **arrays)
        _refused(out)


def test_truncated_flipped_empty_and_foreign_files(snsc, tmp_path):
    blob = snsc.read_bytes()
    out = tmp_path / "x.snsc"
    rng = np.random.default_rng(11)
    for cut in [0, 1, 10, 100, len(blob) // 3, len(blob) // 2, len(blob) - 22, len(blob) - 1]:
        out.write_bytes(blob[:cut])
        _refused(out)
    for pos in rng.integers(0, len(blob), 60):
        b = bytearray(blob)
        b[int(pos)] ^= 1 << int(rng.integers(0, 8))
        out.write_bytes(bytes(b))
        try:
            net = CompiledNetwork.load(out)
        except SNSError:
            continue
        # a flip in a byte nobody reads (zip padding, a timestamp) may load: then it is the same network
        ref = CompiledNetwork.load(snsc)
        assert all(np.array_equal(getattr(net, k), getattr(ref, k)) for k in _ARRAYS)
    out.write_text("version: 1\n")
    _refused(out, "not a compiled network")
    _refused(tmp_path, "directory")
    with pytest.raises(SNSError):
        CompiledNetwork.load(tmp_path / "missing.snsc")


def test_format_1_file_asks_for_recompile(snsc, tmp_path):
    data, meta = _raw(snsc)
    meta["format_version"] = 1
    out = tmp_path / "v1.snsc"
    _seal(out, data, meta)
    _refused(out, "compiled with format 1", "recompile")


def _forged_header(shape: tuple[int, ...]) -> bytes:
    """An .npy member whose header claims ``shape`` (float64) but which holds 16 bytes of data."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buf.getvalue() + b"\0" * 16


def test_zip_bombs_are_refused_without_allocating(snsc, tmp_path):
    out = tmp_path / "bomb.snsc"
    # 1) an array whose header claims 8 TB of data (16 bytes stored)
    data, meta = _raw(snsc)
    blob = io.BytesIO()
    with zipfile.ZipFile(blob, "w") as zf:
        for k, v in data.items():
            zf.writestr(k + ".npy", _forged_header((10**12,)) if k == "nrn" else _npy(v))
        zf.writestr("meta.npy", _npy(np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)))
    out.write_bytes(blob.getvalue())
    _refused(out, "does not match")
    # 2) a highly compressed member (64 MiB of zeros in ~64 kB) over a lowered limit
    blob = io.BytesIO()
    with zipfile.ZipFile(blob, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("nrn.npy", _npy(np.zeros(8 * 2**20)))
    out.write_bytes(blob.getvalue())
    assert out.stat().st_size < 2**20
    env = dict(os.environ, SNS_MAX_SNSC_BYTES="1000000")
    code = (
        "import sys\nfrom sns_compiler.compiler import CompiledNetwork\n"
        "from sns_compiler.errors import SNSError\n"
        "try:\n    CompiledNetwork.load(sys.argv[1])\nexcept SNSError as e:\n    print(e)\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code, str(out)], env=env, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0 and "exceeds the limit" in res.stdout and "SNS_MAX_SNSC_BYTES" in res.stdout, (
        res
    )


def _npy(a: np.ndarray) -> bytes:
    b = io.BytesIO()
    np.save(b, a)
    return b.getvalue()


def test_cli_run_on_tampered_snsc_exits_2(snsc, tmp_path):
    data, meta = _raw(snsc)
    data["ch_idx"] = _set(data["ch_idx"], 0, 10**6)
    bad = tmp_path / "bad.snsc"
    _seal(bad, data, meta)
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "sns_compiler.cli",
            "run",
            str(bad),
            "--duration",
            "10ms",
            "--out",
            str(tmp_path / "r.npz"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and "corrupted compiled network" in res.stderr
    assert str(bad) in res.stderr
    assert not (tmp_path / "r.npz").exists()
