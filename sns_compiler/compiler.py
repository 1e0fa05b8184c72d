"""Compile a NetworkGraph to plain arrays (CSR by postsynaptic neuron) and save/load them.

Compiling is O(neurons + synapses) in memory and O(S log S) in time (two sorts); nothing N×N is
ever built. A compiled network saves to one ``.snsc`` file (an uncompressed numpy archive read
with ``allow_pickle=False``) carrying the SHA-256 of every source file.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from . import fileio
from .errors import Loc, SNSError, did_you_mean
from .fields import (
    NAP,
    NAP_KH,
    NAP_KM,
    NAP_ROWS,
    NAP_ROWS_V2,
    NAP_ROWS_V3,
    NAP_STATE,
    NAP_TAU,
    NAP_TAUM,
    NAP_TAUMMAX,
    NRN_C,
    NRN_GM,
    NRN_GMER,
    NRN_IBIAS,
    NRN_ROWS,
)
from .graph import NetworkGraph, name_matcher
from .provenance import Provenance
from .stimuli import REQUIRED_KEYS, stimulus_problem

#: 2: checksum in the metadata, every array validated on load; 3: nap_par gains row 9 (τ_m) and
#: the initial gate states nap_m0, nap_h0 are stored; 4: nap_par gains row 10 (τ_m,max). Format-2
#: and -3 files still load (the rows they lack are 0: the m gate they computed).
FORMAT_VERSION = 4
"""Format version written into every new ``.snsc`` (4: ``nap_par`` has 11 rows, τ_m,max included)."""
READABLE_VERSIONS = (2, 3, 4)
"""Format versions ``CompiledNetwork.load`` reads; older ones are upgraded in memory on load."""


@dataclass
class CompiledNetwork:
    """Everything the simulator needs, as arrays, in canonical units (mV, nA, µS, nF, ms).

    N neurons; S synapses, sorted by postsynaptic neuron (CSR); n_cls activation classes, one per
    distinct (presynaptic neuron, E_lo, E_hi), so that synapses sharing a threshold share one
    activation; n_nap neurons with a persistent sodium (NaP) current; n_ch input channels.

    Attributes:
        names: hierarchical neuron names, length N, in network order.
        nrn: (4, N) rows C [nF], G_m [µS], G_m·E_r [nA], I_bias [nA].
        E_r: resting potential [mV] per neuron.
        V0: initial membrane potential [mV] per neuron.
        R: operating range [mV] of each neuron above E_r (the R of the design rules).
        cls_pre: int32[n_cls], the presynaptic neuron of each class.
        cls_par: (2, n_cls) rows E_lo [mV] and 1/(E_hi − E_lo) [1/mV] of the synapse threshold.
        indptr: int64[N+1], the CSR row pointers: synapses onto neuron i are
            ``indptr[i]:indptr[i+1]``.
        syn_cls: int32[S], the class (presynaptic activation) each synapse reads.
        syn_w: (2, S) rows g_max [µS] and g_max·E_syn [nA]; float32 when compiled compact.
        syn_pre: int32[S], presynaptic neuron of each synapse (for inspection; the kernel does not
            read it).
        nap_idx: int64[n_nap], the neurons with a NaP current.
        nap_par: (11, n_nap) gate parameters, rows as ``sns_compiler.fields.NAP_ROWS`` (row 9:
            τ_m [ms], row 10: τ_m,max [ms]).
        input_names: input channel names, length n_ch.
        ch_ptr: int64[n_ch+1], channel c drives the neurons ``ch_idx[ch_ptr[c]:ch_ptr[c+1]]``.
        ch_idx: int64, the driven neurons of all channels, channel after channel.
        ch_scale: float64[n_ch], nA injected per unit of the channel's value.
        nap_m0: initial m gate per NaP neuron; NaN means the steady state at V0.
        nap_h0: initial h gate per NaP neuron; NaN means the steady state at V0.
        meta: JSON metadata (sources with SHA-256, parameters, record patterns, stimuli, dt [ms],
            duration [ms], instances, synapse type names, format version).
        provenance: the statements, CSR permutation and parameter values the arrays were built
            from (in memory only; None for a network loaded from a ``.snsc``); see
            ``sns_compiler.provenance``.
    """

    names: list[str]
    nrn: np.ndarray  # (4, N): C, G_m, G_m·E_r, I_bias
    E_r: np.ndarray
    V0: np.ndarray
    R: np.ndarray
    cls_pre: np.ndarray  # int32[n_cls]
    cls_par: np.ndarray  # (2, n_cls): E_lo, 1/(E_hi − E_lo)
    indptr: np.ndarray  # int64[N+1]
    syn_cls: np.ndarray  # int32[S]
    syn_w: np.ndarray  # (2, S): g_max, g_max·E_syn
    syn_pre: np.ndarray  # int32[S] (for inspection; not used by the kernel)
    nap_idx: np.ndarray  # int64[n_nap]
    nap_par: np.ndarray  # (11, n_nap): rows as sns_compiler.fields.NAP_ROWS (9: τ_m, 10: τ_m,max, ms)
    input_names: list[str]
    ch_ptr: np.ndarray  # int64[n_ch+1]
    ch_idx: np.ndarray  # int64
    ch_scale: np.ndarray  # float64[n_ch] nA per unit
    #: initial NaP gate states, float64[n_nap]; NaN: the steady state at V0
    nap_m0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    nap_h0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    meta: dict[str, Any] = field(default_factory=dict)
    #: statements, CSR permutation and parameter values it was built from (in memory only;
    #: None for a network loaded from a .snsc); see sns_compiler.provenance
    provenance: Provenance | None = field(default=None, repr=False, compare=False)
    _index: dict[str, int] | None = field(default=None, repr=False)

    @property
    def n_neurons(self) -> int:
        """Number of neurons N (the length of every per-neuron array)."""
        return len(self.names)

    @property
    def n_synapses(self) -> int:
        """Number of synapses S (entries of the CSR arrays ``syn_cls``, ``syn_w``, ``syn_pre``)."""
        return int(self.syn_cls.shape[0])

    @property
    def dt(self) -> float | None:
        """Time step [ms] set by the network file's ``simulation.dt``; None if the file sets none."""
        return self.meta.get("dt")

    def neuron_index(self, name: str) -> int:
        """Index of a neuron by hierarchical name (SNSError with a suggestion if unknown)."""
        if self._index is None:
            self._index = {n: i for i, n in enumerate(self.names)}
        try:
            return self._index[name]
        except KeyError:
            raise SNSError.at(
                None,
                f"no neuron named '{name}'{did_you_mean(name, self.names)}",
                "a hierarchical neuron name such as 'hc.left'",
            ) from None

    def indices(self, pattern: str) -> np.ndarray:
        """Indices of neurons whose names match a glob (in network order)."""
        match = name_matcher(pattern)
        return np.array([i for i, n in enumerate(self.names) if match(n)], dtype=np.int64)

    def input_index(self, name: str) -> int:
        """Position of an input channel in ``input_names`` (the column it takes in a drive array).

        Args:
            name: the channel's name as declared under ``inputs``.

        Raises:
            SNSError: no channel has that name (the message suggests the closest one).
        """
        try:
            return self.input_names.index(name)
        except ValueError:
            raise SNSError.at(
                None,
                f"no input channel '{name}'{did_you_mean(name, self.input_names)}",
                "an input declared under 'inputs'",
            ) from None

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path, flag: str = "output") -> None:
        """Write atomically to ``path`` (.snsc): arrays plus JSON metadata (with the format version
        and a SHA-256 checksum of everything else), no pickle.

        Args:
            path: the output file.
            flag: the command-line flag (or description) that named it, for error messages.

        Raises:
            SNSError: the target cannot be written (a directory, no permission, a full disk);
                an existing file is then left unchanged.
        """
        arrays = {k: np.ascontiguousarray(getattr(self, k)) for k in (*_ARRAYS, *_GATE_ARRAYS)}
        arrays["names"] = np.array(self.names, dtype=np.str_)
        arrays["input_names"] = np.array(self.input_names, dtype=np.str_)
        meta = {k: v for k, v in self.meta.items() if k not in ("format_version", "checksum")}
        meta["format_version"] = FORMAT_VERSION
        meta["checksum"] = _checksum(arrays, meta)
        arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
        atomic_savez(path, arrays, flag)

    @classmethod
    def load(cls, path: str | Path) -> CompiledNetwork:
        """Read a .snsc, checking everything the kernel will trust (see :func:`validate_arrays`).

        Files of older formats (``READABLE_VERSIONS``) are upgraded in memory. The result has no
        provenance, so ``sns_compiler.provenance.apply_values`` cannot be used on it.

        Args:
            path: the ``.snsc`` file written by ``save`` (``sns compile``).

        Raises:
            SNSError: naming the file, for one that is missing, truncated, corrupted (checksum
                mismatch), of an unknown format version, or whose arrays or metadata are not
                those of a compiled network.
        """
        where = Loc(str(path))
        expected = "a .snsc file written by 'sns compile'"
        data = fileio.load_npz(path, "compiled network", expected)
        version = _peek_version(data)
        arrays = (*_ARRAYS, *(_GATE_ARRAYS if version != 2 else ()))
        missing = [k for k in (*arrays, "names", "input_names", "meta") if k not in data]
        if missing:
            raise SNSError.at(where, f"not a compiled network (missing {', '.join(missing)})", expected)
        extra = sorted(set(data) - {*arrays, "names", "input_names", "meta"})
        if extra:
            raise SNSError.at(where, f"not a compiled network (unknown array {extra[0]!r})", expected)
        raw = data.pop("meta")
        if raw.dtype != np.uint8 or raw.ndim != 1:
            raise SNSError.at(where, "not a compiled network (metadata is not JSON bytes)", expected)
        try:
            meta = json.loads(raw.tobytes().decode("utf-8"), parse_constant=_no_constant)
        except (ValueError, UnicodeDecodeError, RecursionError) as exc:
            raise SNSError.at(
                where, f"corrupted compiled network (metadata: {str(exc)[:80]})", expected
            ) from None
        if not isinstance(meta, dict):
            raise SNSError.at(where, "corrupted compiled network (metadata is not a mapping)", expected)
        version = meta.get("format_version")
        if type(version) is not int or version not in READABLE_VERSIONS:
            raise SNSError.at(
                where,
                f"compiled with format {str(version)[:20]}",
                f"format {FORMAT_VERSION}; recompile it with 'sns compile'",
            )
        checksum = meta.pop("checksum", None)
        if checksum != _checksum(data, meta):
            raise SNSError.at(
                where,
                "corrupted compiled network (checksum mismatch: the file was changed after 'sns compile')",
                "an unmodified .snsc; recompile it",
            )
        meta = validate_meta(meta, where)
        if version == 2:
            data = upgrade_v2(data)
        if version in (2, 3):
            data = upgrade_v3(data)
        validate_arrays(data, meta, where)
        meta["format_version"] = FORMAT_VERSION
        kw = {k: data[k] for k in (*_ARRAYS, *_GATE_ARRAYS)}
        return cls(
            names=[str(s) for s in data["names"]],
            input_names=[str(s) for s in data["input_names"]],
            meta=meta,
            **kw,
        )


def _peek_version(data: dict[str, np.ndarray]) -> Any:
    """The format version in the metadata, or None when it cannot be read (checked later)."""
    raw = data.get("meta")
    if raw is None or raw.dtype != np.uint8 or raw.ndim != 1:
        return None
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"), parse_constant=_no_constant)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None
    return meta.get("format_version") if isinstance(meta, dict) else None


def upgrade_v2(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Format-2 arrays as format 3: nap_par gains the τ_m row (0 ms: m = m∞(V), as format 2
    computed it) and the initial gates are NaN (steady state at V0). Shapes are left to
    :func:`validate_arrays` when nap_par is not (9, n)."""
    out = dict(data)
    par = out["nap_par"]
    if par.ndim == 2 and par.shape[0] == NAP_ROWS_V2 and par.dtype == np.float64:
        out["nap_par"] = np.vstack([par, np.zeros((1, par.shape[1]))])
    n = par.shape[1] if par.ndim == 2 else 0
    out["nap_m0"] = np.full(n, np.nan)
    out["nap_h0"] = np.full(n, np.nan)
    return out


def upgrade_v3(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Format-3 arrays as format 4: nap_par gains the τ_m,max row (0 ms: not used, as format 3
    computed it). Shapes are left to :func:`validate_arrays` when nap_par is not (10, n)."""
    out = dict(data)
    par = out["nap_par"]
    if par.ndim == 2 and par.shape[0] == NAP_ROWS_V3 and par.dtype == np.float64:
        out["nap_par"] = np.vstack([par, np.zeros((1, par.shape[1]))])
    return out


def _no_constant(name: str) -> Any:
    raise ValueError(f"non-finite number {name}")


def _checksum(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> str:
    """SHA-256 over every array (name, dtype, shape, bytes) and the metadata without the checksum."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        if k == "meta":
            continue
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    body = {k: v for k, v in meta.items() if k != "checksum"}
    h.update(json.dumps(body, sort_keys=True).encode())
    return h.hexdigest()


class _Instance(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    template: str
    first: int = Field(ge=0)
    stop: int = Field(ge=0)
    loc: str


class _Meta(BaseModel):
    """The metadata of a .snsc (every field checked for type: it steers the simulator)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    format_version: int
    sources: dict[str, str]
    params: dict[str, str]
    record: list[str]
    stimuli: list[dict[str, str | float | int | None]]
    dt: float | None = Field(gt=0, allow_inf_nan=False)
    duration: float | None = Field(ge=0, allow_inf_nan=False)
    instances: dict[str, _Instance]
    syn_type_names: list[str]
    compact: bool


def validate_meta(meta: dict[str, Any], where: Loc) -> dict[str, Any]:
    """Check the metadata of a ``.snsc`` (field names, types, dt > 0, duration >= 0).

    Args:
        meta: the decoded JSON metadata of the archive.
        where: the file position errors are reported at.

    Returns:
        ``meta`` itself, unchanged, when it is valid.

    Raises:
        SNSError: a field is missing, unknown or of the wrong type (the file is corrupted).
    """
    try:
        _Meta.model_validate(meta)
    except ValidationError as exc:
        e = exc.errors(include_url=False)[0]
        field_ = ".".join(str(p) for p in e["loc"])
        raise SNSError.at(
            where,
            f"corrupted compiled network (metadata '{field_}': {e['msg']})",
            "a .snsc file; recompile it",
        ) from None
    return meta


def validate_arrays(d: dict[str, np.ndarray], meta: dict[str, Any], where: Loc) -> None:
    """Every array the kernel indexes or divides by: dtype, shape, index ranges, monotone pointers,
    finite parameters, C > 0 and G_m > 0 (so V∞ = I/G and exp(−G·dt/C) are defined)."""

    def bad(msg: str) -> SNSError:
        return SNSError.at(where, f"corrupted compiled network ({msg})", "a .snsc file; recompile it")

    def need(name: str, dtypes: tuple[str, ...], shape: tuple[int | None, ...]) -> np.ndarray:
        a = d[name]
        if a.dtype.name not in dtypes:
            raise bad(f"'{name}' has dtype {a.dtype}, expected {' or '.join(dtypes)}")
        if a.ndim != len(shape) or any(w is not None and w != n for w, n in zip(shape, a.shape, strict=True)):
            want = "(" + ", ".join("?" if w is None else str(w) for w in shape) + ")"
            raise bad(f"'{name}' has shape {a.shape}, expected {want}")
        return a

    def finite(name: str, a: np.ndarray) -> None:
        if a.size and not np.isfinite(a).all():
            raise bad(f"'{name}' holds a non-finite value")

    def in_range(name: str, a: np.ndarray, n: int) -> None:
        if a.size and (a.min() < 0 or a.max() >= n):
            raise bad(f"'{name}' holds an index outside 0..{n - 1}")

    def pointers(name: str, a: np.ndarray, end: int) -> None:
        if a[0] != 0 or a[-1] != end or (len(a) > 1 and np.any(np.diff(a) < 0)):
            raise bad(f"'{name}' is not a monotone pointer array from 0 to {end}")

    names = d["names"]
    if names.ndim != 1 or names.dtype.kind != "U":
        raise bad(f"'names' has dtype {names.dtype} and shape {names.shape}, expected a list of names")
    n = len(names)
    if n == 0:
        raise bad("no neurons")
    if len(set(names.tolist())) != n:
        raise bad("duplicate neuron names")
    nrn = need("nrn", ("float64",), (NRN_ROWS, n))
    finite("nrn", nrn)
    if not (nrn[NRN_C] > 0).all():
        raise bad("a capacitance C is not positive")
    if not (nrn[NRN_GM] > 0).all():
        raise bad("a leak conductance G_m is not positive")
    for k in ("E_r", "V0", "R"):
        finite(k, need(k, ("float64",), (n,)))
    cls_pre = need("cls_pre", ("int32",), (None,))
    n_cls = len(cls_pre)
    in_range("cls_pre", cls_pre, n)
    finite("cls_par", need("cls_par", ("float64",), (2, n_cls)))
    syn_cls = need("syn_cls", ("int32",), (None,))
    n_syn = len(syn_cls)
    in_range("syn_cls", syn_cls, n_cls)
    pointers("indptr", need("indptr", ("int64",), (n + 1,)), n_syn)
    syn_w = need("syn_w", ("float32", "float64") if meta["compact"] else ("float64",), (2, n_syn))
    finite("syn_w", syn_w)
    syn_pre = need("syn_pre", ("int32",), (n_syn,))
    in_range("syn_pre", syn_pre, n)
    if n_syn and not np.array_equal(cls_pre[syn_cls], syn_pre):
        raise bad("'syn_pre' does not match the presynaptic neurons of 'syn_cls'")
    nap_idx = need("nap_idx", ("int64",), (None,))
    in_range("nap_idx", nap_idx, n)
    if len(np.unique(nap_idx)) != len(nap_idx):
        raise bad("'nap_idx' names a neuron twice")
    nap_par = need("nap_par", ("float64",), (NAP_ROWS, len(nap_idx)))
    finite("nap_par", nap_par)
    if len(nap_idx) and not (
        (nap_par[NAP_TAU] > 0).all() and (nap_par[NAP_KM] > 0).all() and (nap_par[NAP_KH] > 0).all()
    ):
        raise bad("a NaP tau_h_max, K_m or K_h is not positive")
    if len(nap_idx) and not (nap_par[NAP_TAUM] >= 0).all():
        raise bad("a NaP tau_m is negative")
    if len(nap_idx) and not (nap_par[NAP_TAUMMAX] >= 0).all():
        raise bad("a NaP tau_m_max is negative")
    for key, decl in zip(_GATE_ARRAYS, NAP_STATE.values(), strict=True):
        gate = need(key, ("float64",), (len(nap_idx),))
        given = gate[~np.isnan(gate)]
        if given.size and not ((given >= decl.lower) & (given <= decl.upper)).all():
            raise bad(f"'{key}' holds a value outside [0, 1] (NaN means the steady state)")
    inputs = d["input_names"]
    if inputs.ndim != 1 or (inputs.size and inputs.dtype.kind != "U"):
        raise bad("'input_names' is not a list of names")
    n_ch = len(inputs)
    ch_idx = need("ch_idx", ("int64",), (None,))
    in_range("ch_idx", ch_idx, n)
    pointers("ch_ptr", need("ch_ptr", ("int64",), (n_ch + 1,)), len(ch_idx))
    finite("ch_scale", need("ch_scale", ("float64",), (n_ch,)))
    for inst in meta["instances"].values():
        if not inst["first"] <= inst["stop"] <= n:
            raise bad("an instance's neuron range is outside the network")
    known = set(inputs.tolist())
    for st in meta["stimuli"]:
        if st.get("input") not in known or st.get("kind") not in REQUIRED_KEYS:
            raise bad("a stimulus names an unknown input or kind")
        for k, v in st.items():
            if isinstance(v, float) and not np.isfinite(v):
                raise bad(f"stimulus value '{k}' is not finite")
        problem = stimulus_problem(st)
        if problem:
            raise bad(f"stimulus: {problem[1]}")


_ARRAYS = (
    "nrn",
    "E_r",
    "V0",
    "R",
    "cls_pre",
    "cls_par",
    "indptr",
    "syn_cls",
    "syn_w",
    "syn_pre",
    "nap_idx",
    "nap_par",
    "ch_ptr",
    "ch_idx",
    "ch_scale",
)
#: arrays added by format 3 (initial NaP gate states; NaN: steady state at V0)
_GATE_ARRAYS = ("nap_m0", "nap_h0")


def atomic_savez(path: str | Path, arrays: dict[str, np.ndarray], flag: str = "output") -> None:
    """np.savez through :func:`sns_compiler.fileio.atomic_savez` (checked target, temp + rename)."""
    fileio.atomic_savez(path, arrays, flag)


def compile_graph(g: NetworkGraph, compact: bool = False) -> CompiledNetwork:
    """Flatten a NetworkGraph into kernel arrays.

    Synapses are sorted by postsynaptic neuron (stable, so statement order is kept within a
    row) and grouped into activation classes of equal (presynaptic neuron, E_lo, E_hi). Takes
    O(neurons + synapses) memory and O(S log S) time.

    Args:
        g: the elaborated network (canonical units: mV, nA, µS, nF, ms).
        compact: store g and g·E_syn as float32 (12 instead of 20 bytes per synapse; sums stay
            float64): faster for networks whose synapses do not fit in cache, at a relative
            weight error of ~6e-8. The default keeps float64.

    Returns:
        The compiled network, with the graph's provenance (for value-only changes).
    """
    n = g.n_neurons
    nb = g.neurons
    nrn = np.empty((NRN_ROWS, n))
    nrn[NRN_C] = nb["C"]
    nrn[NRN_GM] = nb["G_m"]
    nrn[NRN_GMER] = nb["G_m"] * nb["E_r"]
    nrn[NRN_IBIAS] = nb["I_bias"]
    # activation classes: distinct (pre, E_lo, E_hi)
    S = g.n_synapses
    pre = g.pre.astype(np.int64)
    lo = g.syn["E_lo"]
    hi = g.syn["E_hi"]
    if S:
        order = np.lexsort((hi, lo, pre))
        p_s, lo_s, hi_s = pre[order], lo[order], hi[order]
        new = np.ones(S, dtype=bool)
        new[1:] = (p_s[1:] != p_s[:-1]) | (lo_s[1:] != lo_s[:-1]) | (hi_s[1:] != hi_s[:-1])
        cls_of_sorted = np.cumsum(new) - 1
        cls = np.empty(S, dtype=np.int64)
        cls[order] = cls_of_sorted
        cls_pre = p_s[new].astype(np.int32)
        cls_par = np.vstack([lo_s[new], 1.0 / (hi_s[new] - lo_s[new])])
    else:
        cls = np.zeros(0, dtype=np.int64)
        cls_pre = np.zeros(0, dtype=np.int32)
        cls_par = np.zeros((2, 0))
    # CSR by postsynaptic neuron (stable: statement order within a row)
    post = g.post.astype(np.int64)
    by_post = np.argsort(post, kind="stable")
    counts = np.bincount(post, minlength=n) if S else np.zeros(n, dtype=np.int64)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    gmax = g.syn["g_max"][by_post]
    syn_w = np.vstack([gmax, gmax * g.syn["E_syn"][by_post]])
    if compact:
        syn_w = syn_w.astype(np.float32)
    syn_cls = cls[by_post].astype(np.int32)
    syn_pre = pre[by_post].astype(np.int32)
    # NaP
    has = g.has_nap
    nap_idx = np.nonzero(has)[0].astype(np.int64)
    nap_par = np.vstack([g.nap[f][has] for f in NAP]) if len(nap_idx) else np.zeros((NAP_ROWS, 0))
    nap_m0, nap_h0 = (
        g.nap[f][has].copy() if f in g.nap else np.full(len(nap_idx), np.nan) for f in NAP_STATE
    )
    # inputs
    input_names = list(g.inputs)
    ch_ptr = np.zeros(len(input_names) + 1, dtype=np.int64)
    parts = [g.inputs[k].targets.astype(np.int64) for k in input_names]
    for c, part in enumerate(parts):
        ch_ptr[c + 1] = ch_ptr[c] + len(part)
    ch_idx = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
    ch_scale = np.array([g.inputs[k].scale for k in input_names], dtype=np.float64)
    meta = {
        "sources": g.sources,
        "params": g.params,
        "record": g.record,
        "stimuli": g.stimuli,
        "dt": g.dt,
        "duration": g.duration,
        "instances": {
            p: {"template": i.template, "first": i.first, "stop": i.stop, "loc": i.loc}
            for p, i in g.instances.items()
        },
        "syn_type_names": g.syn_type_names,
        "compact": bool(compact),
    }
    el = g.elaborator
    provenance = Provenance(
        syn_stmt=g.syn_stmt[by_post].astype(np.int32),
        stmt_locs=list(g.syn_stmt_locs),
        stmt_instances=list(g.syn_stmt_instances),
        csr_order=by_post.astype(np.int64),
        instance_params={p: dict(i.params) for p, i in g.instances.items()},
        params=dict(el.overrides) if el is not None else {},
        graph=g,
    )
    return CompiledNetwork(
        names=list(g.names),
        nrn=nrn,
        E_r=nb["E_r"].copy(),
        V0=nb["V0"].copy(),
        R=nb["R"].copy(),
        cls_pre=cls_pre,
        cls_par=cls_par,
        indptr=indptr,
        syn_cls=syn_cls,
        syn_w=syn_w,
        syn_pre=syn_pre,
        nap_idx=nap_idx,
        nap_par=nap_par,
        nap_m0=nap_m0,
        nap_h0=nap_h0,
        input_names=input_names,
        ch_ptr=ch_ptr,
        ch_idx=ch_idx,
        ch_scale=ch_scale,
        meta=meta,
        provenance=provenance,
    )
