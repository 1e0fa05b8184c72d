"""The flattened network: columnar neuron and synapse tables, and a networkx view of them.

Elaboration produces a :class:`NetworkGraph`; the compiler reads it. Its ``to_networkx()`` gives a
MultiDiGraph whose nodes are neurons (hierarchical names, parameters in canonical units, the
instance path) and whose edges are synapses, for users to inspect; ``from_networkx`` turns an
edited graph back into tables that compile.
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

from .fields import NAP, NAP_STATE, NEURON, SYNAPSE, UNITS

#: graph columns, declared in sns_compiler.fields (NaP: its parameters, then the initial gates)
NEURON_FIELDS = tuple(NEURON)
"""Keys of ``NetworkGraph.neurons``: the neuron parameters declared in ``sns_compiler.fields``."""
NAP_FIELDS = tuple(NAP) + tuple(NAP_STATE)
"""Keys of ``NetworkGraph.nap``: the NaP parameters, then the initial gates m0, h0."""
SYN_FIELDS = tuple(SYNAPSE)
"""Keys of ``NetworkGraph.syn``: the synapse parameters declared in ``sns_compiler.fields``."""


def name_matcher(pattern: str):
    """A predicate for a glob over hierarchical names, where ``[3]`` is a group index, not a
    character class. The pattern is translated once; apply the predicate to many names."""
    rx = re.compile(fnmatch.translate(re.sub(r"\[(\d+)\]", r"[[]\1]", pattern)))
    return lambda name: name == pattern or rx.match(name) is not None


@dataclass
class InstanceInfo:
    """One template instance in the hierarchy.

    Attributes:
        path: the instance path, e.g. ``leg_L1.ctr``.
        template: the template it instantiates (as named, with any import alias).
        loc: ``file:line:col`` of the instance statement.
        params: its parameters as evaluated (name → value text with unit).
        ports: port name → (direction ``in``/``out``/``inout``, neuron indices).
        first: index of its first neuron.
        stop: one past its last neuron: neurons ``first:stop`` belong to it (contiguous).
    """

    path: str
    template: str
    loc: str
    params: dict[str, str] = field(default_factory=dict)
    ports: dict[str, tuple[str, list[int]]] = field(default_factory=dict)  # name -> (dir, indices)
    first: int = 0
    stop: int = 0  # neurons [first, stop) belong to this instance (contiguous)


@dataclass
class InputChannel:
    """A named input of the network: a value fed in at run time, injected as current.

    Attributes:
        name: the channel's name as declared under ``inputs``.
        targets: indices of the neurons it drives.
        scale: current [nA] injected into each target per unit of the channel's value.
    """

    name: str
    targets: np.ndarray  # neuron indices
    scale: float  # nA per unit value


@dataclass
class NetworkGraph:
    """Flattened network in canonical units (mV, nA, µS, nF, ms). Absolute potentials.

    N neurons in network order, S synapses in statement order.

    Attributes:
        names: hierarchical neuron names, length N.
        neurons: ``NEURON_FIELDS`` -> float64[N] (C [nF], G_m [µS], E_r [mV], ...).
        nap: ``NAP_FIELDS`` -> float64[N]; NaN where the neuron has no NaP current, and m0, h0
            also NaN where they default to the steady state at V0.
        neuron_type: the neuron type each neuron was declared with.
        neuron_instance: the instance path each neuron belongs to ('' at the top level).
        neuron_loc: ``file:line:col`` of each neuron's declaration.
        pre: int64[S], presynaptic neuron of each synapse.
        post: int64[S], postsynaptic neuron of each synapse.
        syn: ``SYN_FIELDS`` -> float64[S] (g_max [µS], E_syn, E_lo, E_hi [mV], ...).
        syn_type: int32[S], index into ``syn_type_names``.
        syn_stmt: int32[S], index into ``syn_stmt_locs`` (the statement that made the synapse).
        syn_type_names: names of the synapse types used.
        syn_stmt_locs: ``file:line:col`` of each synapse statement.
        instances: instance path -> its template, parameters, ports and neuron range.
        inputs: channel name -> its targets and scale.
        stimuli: the stimulus entries of the file (times in ms, amplitudes in nA).
        record: the name patterns the file asks to record.
        dt: time step [ms] from ``simulation.dt``, or None.
        duration: run length [ms] from ``simulation.duration``, or None.
        sources: display path -> SHA-256 of every source file read.
        params: parameter overrides applied (name -> value as written).
        syn_stmt_instances: instance path of the body each statement is written in ('' at the
            top level).
        elaborator: the Elaborator that built the graph (for value-only changes, see
            ``sns_compiler.provenance``).
    """

    names: list[str]
    neurons: dict[str, np.ndarray]  # NEURON_FIELDS -> float64[N]
    nap: dict[str, np.ndarray]  # NAP_FIELDS -> float64[N] (NaN where the neuron has no NaP;
    #                             m0, h0 also NaN where they default to the steady state at V0)
    neuron_type: list[str]
    neuron_instance: list[str]
    neuron_loc: list[str]
    pre: np.ndarray  # int64[S]
    post: np.ndarray
    syn: dict[str, np.ndarray]  # SYN_FIELDS -> float64[S]
    syn_type: np.ndarray  # int32[S] index into syn_type_names
    syn_stmt: np.ndarray  # int32[S] index into syn_stmt_locs
    syn_type_names: list[str]
    syn_stmt_locs: list[str]
    instances: dict[str, InstanceInfo]
    inputs: dict[str, InputChannel]
    stimuli: list[dict[str, Any]]
    record: list[str]
    dt: float | None = None
    duration: float | None = None
    sources: dict[str, str] = field(default_factory=dict)  # display path -> sha256
    params: dict[str, str] = field(default_factory=dict)
    #: the instance path of the body each statement is written in ('' at the top level)
    syn_stmt_instances: list[str] = field(default_factory=list)
    #: the Elaborator that built the graph (for value-only changes, sns_compiler.provenance)
    elaborator: Any = field(default=None, repr=False, compare=False)

    @property
    def n_neurons(self) -> int:
        """Number of neurons N (the length of every neuron column)."""
        return len(self.names)

    @property
    def n_synapses(self) -> int:
        """Number of synapses S (the length of every synapse column)."""
        return int(self.pre.shape[0])

    @property
    def has_nap(self) -> np.ndarray:
        """bool[N]: True for the neurons that carry a persistent sodium (NaP) current."""
        return ~np.isnan(self.nap["G_Na"])

    def index(self) -> dict[str, int]:
        """Mapping from hierarchical neuron name to its row in the neuron columns (built anew)."""
        return {n: i for i, n in enumerate(self.names)}

    def to_networkx(self) -> nx.MultiDiGraph:
        """A MultiDiGraph view: nodes = neurons, edges = synapses, all attributes canonical."""
        g = nx.MultiDiGraph(sources=dict(self.sources), units=dict(UNITS))
        has_nap = self.has_nap
        for i, name in enumerate(self.names):
            attrs: dict[str, Any] = {f: float(self.neurons[f][i]) for f in NEURON_FIELDS}
            if has_nap[i]:
                attrs["nap"] = {f: float(self.nap[f][i]) for f in NAP_FIELDS}
            attrs.update(
                index=i, type=self.neuron_type[i], instance=self.neuron_instance[i], loc=self.neuron_loc[i]
            )
            g.add_node(name, **attrs)
        for s in range(self.n_synapses):
            a, b = int(self.pre[s]), int(self.post[s])
            g.add_edge(
                self.names[a],
                self.names[b],
                key=s,
                type=self.syn_type_names[self.syn_type[s]],
                loc=self.syn_stmt_locs[self.syn_stmt[s]],
                **{f: float(self.syn[f][s]) for f in SYN_FIELDS},
            )
        g.graph["instances"] = {
            p: {
                "template": inf.template,
                "loc": inf.loc,
                "params": inf.params,
                "ports": {k: v[0] for k, v in inf.ports.items()},
            }
            for p, inf in self.instances.items()
        }
        return g

    @classmethod
    def from_networkx(cls, g: nx.MultiDiGraph) -> NetworkGraph:
        """Tables from a (possibly edited) MultiDiGraph laid out as :meth:`to_networkx` makes it."""
        names = list(g.nodes)
        idx = {n: i for i, n in enumerate(names)}
        nd = g.nodes
        neurons = {f: np.array([float(nd[n][f]) for n in names]) for f in NEURON_FIELDS}
        missing = {f: 0.0 if f in ("tau_m", "tau_m_max") else np.nan for f in NAP_FIELDS}  # older graphs
        nap = {
            f: np.array(
                [float(nd[n]["nap"].get(f, missing[f])) if nd[n].get("nap") else np.nan for n in names]
            )
            for f in NAP_FIELDS
        }
        edges = list(g.edges(data=True))
        type_names = sorted({str(d.get("type", "")) for _, _, d in edges})
        tix = {t: i for i, t in enumerate(type_names)}
        locs = sorted({str(d.get("loc", "")) for _, _, d in edges})
        lix = {t: i for i, t in enumerate(locs)}
        return cls(
            names=names,
            neurons=neurons,
            nap=nap,
            neuron_type=[str(nd[n].get("type", "")) for n in names],
            neuron_instance=[str(nd[n].get("instance", "")) for n in names],
            neuron_loc=[str(nd[n].get("loc", "")) for n in names],
            pre=np.array([idx[a] for a, _, _ in edges], dtype=np.int64),
            post=np.array([idx[b] for _, b, _ in edges], dtype=np.int64),
            syn={f: np.array([float(d[f]) for _, _, d in edges]) for f in SYN_FIELDS},
            syn_type=np.array([tix[str(d.get("type", ""))] for _, _, d in edges], dtype=np.int32),
            syn_stmt=np.array([lix[str(d.get("loc", ""))] for _, _, d in edges], dtype=np.int32),
            syn_type_names=type_names,
            syn_stmt_locs=locs,
            instances={},
            inputs={},
            stimuli=[],
            record=[],
            sources=dict(g.graph.get("sources", {})),
        )

    def summary(self) -> dict[str, Any]:
        """Counts for ``sns inspect``: neurons, synapses, NaP neurons, neurons per type,
        synapses per type, instances, and targets per input channel (a JSON-ready dict)."""
        types: dict[str, int] = {}
        for t in self.neuron_type:
            types[t] = types.get(t, 0) + 1
        stypes: dict[str, int] = {}
        if self.n_synapses:
            counts = np.bincount(self.syn_type, minlength=len(self.syn_type_names))
            stypes = {t: int(c) for t, c in zip(self.syn_type_names, counts) if c}
        return {
            "neurons": self.n_neurons,
            "synapses": self.n_synapses,
            "nap_neurons": int(self.has_nap.sum()),
            "neuron_types": types,
            "synapse_types": stypes,
            "instances": len(self.instances),
            "inputs": {k: len(v.targets) for k, v in self.inputs.items()},
        }
