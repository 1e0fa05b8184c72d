"""Compile a NetworkGraph to plain arrays (CSR by postsynaptic neuron) and save/load them.

Compiling is O(neurons + synapses) in memory and O(S log S) in time (two sorts); nothing N×N is
ever built. A compiled network saves to one ``.snsc`` file (an uncompressed numpy archive read
with ``allow_pickle=False``) carrying the SHA-256 of every source file.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import Loc, SNSError, did_you_mean
from .graph import NetworkGraph, name_matcher
from .kernel import NRN_C, NRN_GM, NRN_GMER, NRN_IBIAS

FORMAT_VERSION = 1


@dataclass
class CompiledNetwork:
    """Everything the simulator needs, as arrays, in canonical units (mV, nA, µS, nF, ms)."""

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
    nap_par: np.ndarray  # (9, n_nap)
    input_names: list[str]
    ch_ptr: np.ndarray  # int64[n_ch+1]
    ch_idx: np.ndarray  # int64
    ch_scale: np.ndarray  # float64[n_ch] nA per unit
    meta: dict[str, Any] = field(default_factory=dict)
    _index: dict[str, int] | None = field(default=None, repr=False)

    @property
    def n_neurons(self) -> int:
        return len(self.names)

    @property
    def n_synapses(self) -> int:
        return int(self.syn_cls.shape[0])

    @property
    def dt(self) -> float | None:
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
        try:
            return self.input_names.index(name)
        except ValueError:
            raise SNSError.at(
                None,
                f"no input channel '{name}'{did_you_mean(name, self.input_names)}",
                "an input declared under 'inputs'",
            ) from None

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """Write atomically to ``path`` (.snsc): arrays plus JSON metadata, no pickle."""
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        arrays["names"] = np.array(self.names, dtype=np.str_)
        arrays["input_names"] = np.array(self.input_names, dtype=np.str_)
        meta = dict(self.meta, format_version=FORMAT_VERSION)
        arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
        atomic_savez(path, arrays)

    @classmethod
    def load(cls, path: str | Path) -> CompiledNetwork:
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise SNSError.at(Loc(str(path)), "file not found", "a compiled .snsc file") from None
        except (ValueError, OSError) as exc:
            raise SNSError.at(Loc(str(path)), f"not a compiled network ({exc})", "a .snsc file") from None
        missing = [k for k in (*_ARRAYS, "names", "meta") if k not in data]
        if missing:
            raise SNSError.at(
                Loc(str(path)),
                f"not a compiled network (missing {', '.join(missing)})",
                "a .snsc file written by 'sns compile'",
            )
        meta = json.loads(bytes(data["meta"]).decode())
        if meta.get("format_version") != FORMAT_VERSION:
            raise SNSError.at(
                Loc(str(path)),
                f"compiled with format {meta.get('format_version')}",
                f"format {FORMAT_VERSION}; recompile it",
            )
        kw = {k: data[k] for k in _ARRAYS}
        return cls(
            names=[str(s) for s in data["names"]],
            input_names=[str(s) for s in data.get("input_names", np.array([], dtype=np.str_))],
            meta=meta,
            **kw,
        )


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


def atomic_savez(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    """np.savez to a temporary file in the same folder, then rename over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def compile_graph(g: NetworkGraph, compact: bool = False) -> CompiledNetwork:
    """Flatten a NetworkGraph into kernel arrays.

    ``compact=True`` stores g and g·E_syn as float32 (12 instead of 20 bytes per synapse; sums stay
    float64): faster for networks whose synapses do not fit in cache, at a relative weight error
    of ~6e-8. The default keeps float64.
    """
    n = g.n_neurons
    nb = g.neurons
    nrn = np.empty((4, n))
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
    fields = ("G_Na", "E_Na", "S_m", "E_m", "K_m", "S_h", "E_h", "K_h", "tau_h_max")
    nap_par = np.vstack([g.nap[f][has] for f in fields]) if len(nap_idx) else np.zeros((9, 0))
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
        input_names=input_names,
        ch_ptr=ch_ptr,
        ch_idx=ch_idx,
        ch_scale=ch_scale,
        meta=meta,
    )
