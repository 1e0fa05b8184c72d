"""The field table (sns_compiler.fields): one declaration per field, read everywhere (issue 14 item 2).

The NaP activation time constant tau_m and the initial gate states m0, h0 are the proof that a
field is one line: default, dimension, bounds, graph column, kernel row and .snsc validation.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sns_compiler import compile_file, kernel, rules
from sns_compiler import fields as F
from sns_compiler.compiler import _ARRAYS, _GATE_ARRAYS, CompiledNetwork, _checksum
from sns_compiler.elaborate import elaborate
from sns_compiler.errors import SNSError
from sns_compiler.gates import h_inf, initial_gates, m_inf
from sns_compiler.graph import NAP_FIELDS, NEURON_FIELDS

NAP_NET = """version: 1
neuron_types:
  pace: {{nap: {{G_Na: "1 uS"{nap}}}}}
neurons:
  a: {{type: pace{extra}}}
  b: {{}}
"""


def _write(tmp_path: Path, text: str, name: str = "n.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _diag(path: Path) -> list:
    with pytest.raises(SNSError) as info:
        elaborate(path)
    return info.value.diagnostics


def test_kernel_rows_are_the_tables():
    assert (kernel.NRN_C, kernel.NRN_GM, kernel.NRN_GMER, kernel.NRN_IBIAS) == (0, 1, 2, 3)
    assert F.NAP_ROW_NAMES[kernel.NAP_TAUM] == "tau_m" and kernel.NAP_TAUM == 9
    assert F.NAP_ROW_NAMES[kernel.NAP_TAU] == "tau_h_max" and kernel.NAP_ROWS == 11
    assert F.NAP_ROW_NAMES[kernel.NAP_TAUM] == "tau_m" and F.NAP_ROW_NAMES[kernel.NAP_TAUMMAX] == "tau_m_max"
    assert F.NAP_ROW_NAMES[kernel.NAP_EH] == "E_h" and F.NAP_ROW_NAMES[kernel.NAP_G] == "G_Na"
    assert NEURON_FIELDS == ("C", "G_m", "E_r", "I_bias", "R", "V0")
    assert NAP_FIELDS[-4:] == ("tau_m", "tau_m_max", "m0", "h0")


def test_models_take_defaults_from_the_table():
    from sns_compiler.models import NaP

    nap = NaP(G_Na="1 uS")
    for name in ("S_m", "K_m", "S_h", "K_h", "tau_h_max", "tau_m"):
        assert getattr(nap, name) == F.NAP[name].default


def test_bound_messages_come_from_the_table():
    assert F.bound_problem(F.NEURON["C"], 0.0) == "'C' must be > 0, found 0 nF"
    assert F.bound_problem(F.NEURON["G_m"], -1.0) == "'G_m' must be > 0, found -1 µS"
    assert F.bound_problem(F.NAP["tau_m"], 0.0) is None
    assert F.bound_problem(F.NAP["tau_m"], -2.0) == "'tau_m' must be ≥ 0"
    assert F.bound_problem(F.NAP_STATE["m0"], 1.5) == "'m0' must lie in [0, 1], found 1.5"
    assert F.bound_problem(F.NAP_STATE["h0"], 1.0) is None


def test_tau_m_defaults_to_zero_and_is_row_9(tmp_path):
    net = compile_file(_write(tmp_path, NAP_NET.format(nap="", extra="")))
    assert net.nap_par.shape == (11, 1)
    assert net.nap_par[F.NAP_TAUM, 0] == 0.0
    net = compile_file(_write(tmp_path, NAP_NET.format(nap=', tau_m: "2.5 ms"', extra="")))
    assert net.nap_par[F.NAP_TAUM, 0] == 2.5
    net = compile_file(_write(tmp_path, NAP_NET.format(nap=', tau_m: "0.01 s"', extra="")))
    assert net.nap_par[F.NAP_TAUM, 0] == 10.0


def test_negative_or_wrong_tau_m_is_reported_at_its_position(tmp_path):
    (d,) = _diag(_write(tmp_path, NAP_NET.format(nap=', tau_m: "-1 ms"', extra="")))
    assert (d.loc.line, d.loc.col) == (3, 37) and d.message == "'tau_m' must be ≥ 0"
    assert "non-negative time" in d.expected
    (d,) = _diag(_write(tmp_path, NAP_NET.format(nap=', tau_m: "1 mV"', extra="")))
    assert (d.loc.line, d.loc.col) == (3, 38) and "'tau_m' must be a time" in d.message


def test_initial_gates_default_to_nan_and_are_stored(tmp_path):
    net = compile_file(_write(tmp_path, NAP_NET.format(nap="", extra="")))
    assert net.nap_m0.dtype == np.float64 and np.isnan(net.nap_m0).all() and net.nap_m0.shape == (1,)
    assert np.isnan(net.nap_h0).all()
    net = compile_file(_write(tmp_path, NAP_NET.format(nap="", extra=", m0: 0.25, h0: 0.75")))
    assert net.nap_m0.tolist() == [0.25] and net.nap_h0.tolist() == [0.75]


def test_initial_gates_out_of_range_or_without_nap(tmp_path):
    (d,) = _diag(_write(tmp_path, NAP_NET.format(nap="", extra=", m0: 1.5")))
    assert (d.loc.line, d.loc.col) == (5, 23) and d.message == "'m0' must lie in [0, 1], found 1.5"
    text = NAP_NET.format(nap="", extra="").replace("b: {}", "b: {h0: 0.5}")
    (d,) = _diag(_write(tmp_path, text))
    assert (d.loc.line, d.loc.col) == (6, 11) and "has no NaP channel" in d.message
    assert "'nap'" in d.expected
    (d,) = _diag(_write(tmp_path, NAP_NET.format(nap="", extra=', h0: "2 mV"')))
    assert "'h0' must be a dimensionless" in d.message


def test_snsc_round_trip_keeps_tau_m_and_gates(tmp_path):
    net = compile_file(_write(tmp_path, NAP_NET.format(nap=', tau_m: "3 ms"', extra=", h0: 0.5")))
    p = tmp_path / "n.snsc"
    net.save(p)
    back = CompiledNetwork.load(p)
    np.testing.assert_array_equal(back.nap_par, net.nap_par)
    assert back.nap_h0.tolist() == [0.5] and np.isnan(back.nap_m0).all()
    assert back.meta["format_version"] == 4


def _raw(path: Path) -> tuple[dict, dict]:
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(bytes(data.pop("meta")).decode())
    meta.pop("checksum")
    return data, meta


def _seal(path: Path, data: dict, meta: dict) -> None:
    meta = dict(meta, checksum=_checksum(data, meta))
    arrays = dict(data, meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize(
    ("key", "mutate", "words"),
    [
        ("nap_m0", lambda a: np.full_like(a, 1.5), "outside [0, 1]"),
        ("nap_h0", lambda a: np.full_like(a, -0.1), "outside [0, 1]"),
        ("nap_h0", lambda a: a[:0], "shape"),
        ("nap_m0", lambda a: a.astype(np.float32), "dtype"),
        ("nap_par", lambda a: a[:9], "shape"),
        ("nap_par", lambda a: np.vstack([a[:9], -np.ones((1, a.shape[1])), a[10:]]), "tau_m is negative"),
        ("nap_par", lambda a: np.vstack([a[:10], -np.ones((1, a.shape[1]))]), "tau_m_max is negative"),
    ],
)
def test_tampered_gate_arrays_are_refused(tmp_path, key, mutate, words):
    net = compile_file(_write(tmp_path, NAP_NET.format(nap="", extra="")))
    p = tmp_path / "n.snsc"
    net.save(p)
    data, meta = _raw(p)
    data[key] = mutate(data[key])
    _seal(p, data, meta)
    with pytest.raises(SNSError) as info:
        CompiledNetwork.load(p)
    assert "corrupted compiled network" in str(info.value) and words in str(info.value)


def test_format_2_files_still_load(tmp_path):
    """A format-2 file (9 NaP rows, no gate arrays) loads with tau_m = 0 and NaN gates, and runs
    exactly as the same network compiled today."""
    net = compile_file(_write(tmp_path, NAP_NET.format(nap="", extra="")))
    p = tmp_path / "n.snsc"
    net.save(p)
    data, meta = _raw(p)
    data["nap_par"] = data["nap_par"][:9]
    for k in _GATE_ARRAYS:
        del data[k]
    meta["format_version"] = 2
    _seal(p, data, meta)
    back = CompiledNetwork.load(p)
    assert back.nap_par.shape == (11, 1) and back.nap_par[9, 0] == 0.0 and back.nap_par[10, 0] == 0.0
    assert np.isnan(back.nap_m0).all() and np.isnan(back.nap_h0).all()
    for k in _ARRAYS:
        np.testing.assert_array_equal(getattr(back, k), getattr(net, k))
    # a format-2 file carrying format-3 arrays is not a format-2 file
    data["nap_m0"] = np.full(1, np.nan)
    _seal(p, data, meta)
    with pytest.raises(SNSError, match="unknown array 'nap_m0'"):
        CompiledNetwork.load(p)


def test_format_3_files_still_load(tmp_path):
    """A format-3 file (10 NaP rows: tau_m but no tau_m_max) loads with tau_m_max = 0."""
    net = compile_file(_write(tmp_path, NAP_NET.format(nap=', tau_m: "3 ms"', extra=", m0: 0.2")))
    p = tmp_path / "n.snsc"
    net.save(p)
    data, meta = _raw(p)
    data["nap_par"] = data["nap_par"][:10]
    meta["format_version"] = 3
    _seal(p, data, meta)
    back = CompiledNetwork.load(p)
    assert back.nap_par.shape == (11, 1) and back.nap_par[9, 0] == 3.0 and back.nap_par[10, 0] == 0.0
    assert back.nap_m0.tolist() == [0.2]


def test_tau_m_max_is_row_10_and_excludes_tau_m(tmp_path):
    net = compile_file(_write(tmp_path, NAP_NET.format(nap=', tau_m_max: "2 ms"', extra="")))
    assert net.nap_par[F.NAP_TAUMMAX, 0] == 2.0 and net.nap_par[F.NAP_TAUM, 0] == 0.0
    (d,) = _diag(_write(tmp_path, NAP_NET.format(nap=', tau_m: "1 ms", tau_m_max: "2 ms"', extra="")))
    assert "both tau_m" in d.message and d.expected == "one of them"


def test_gate_functions_by_hand():
    """K_h = 0.5, S_h = -0.05 /mV, E_h = -60 mV at V = -60 mV: z = 0.5, h∞ = 1/1.5 = 2/3;
    K_m = 1, S_m = 0.05 /mV, E_m = -40 mV at V = -40 mV: m∞ = 1/2."""
    par = np.zeros((10, 1))
    par[F.NAP_KH], par[F.NAP_SH], par[F.NAP_EH] = 0.5, -0.05, -60.0
    par[F.NAP_KM], par[F.NAP_SM], par[F.NAP_EM] = 1.0, 0.05, -40.0
    assert h_inf(par, np.array([-60.0]))[0] == pytest.approx(2 / 3, rel=1e-15)
    assert m_inf(par, np.array([-40.0]))[0] == 0.5
    m, h = initial_gates(par, np.array([-60.0]), np.array([0.1]), np.array([np.nan]))
    assert m[0] == 0.1 and h[0] == pytest.approx(2 / 3, rel=1e-15)
    # the same numbers as the design rule, which takes potentials relative to rest
    assert h_inf(par, np.array([-50.0]))[0] == pytest.approx(rules.h_inf(10.0, S_h=-0.05, E_h=0.0, K_h=0.5))


def test_rule_decorator_states_every_dimension():
    assert rules.SIGNATURES["transmission"].args == {
        "k": "dimensionless",
        "R": "voltage",
        "dE": "voltage",
        "G_m": "conductance",
        "I_bias": "current",
    }
    assert rules.SIGNATURES["integrator_rate"].result == "voltage_rate"
    with pytest.raises(TypeError, match="dimensions for"):

        @rules.rule("conductance", k="dimensionless")
        def missing(*, k: float, R: float) -> float:  # pragma: no cover - refused
            return k

    with pytest.raises(TypeError, match="R is voltage in other rules"):

        @rules.rule("conductance", R="time")
        def clash(*, R: float) -> float:  # pragma: no cover - refused
            return R

    with pytest.raises(TypeError, match="unknown dimension"):

        @rules.rule("furlong", x="dimensionless")
        def odd(*, x: float) -> float:  # pragma: no cover - refused
            return x

    assert "missing" not in rules.RULES and "clash" not in rules.RULES and "odd" not in rules.RULES
