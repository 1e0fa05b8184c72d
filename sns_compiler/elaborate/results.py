"""The model of elaboration results: positioned raw values, frames, the neuron table and the
synapse statements awaiting their values.

Builders (:mod:`.builders`) append to these; :mod:`.synapses` and :mod:`.core` turn them into the
columns of a :class:`sns_compiler.graph.NetworkGraph`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import Loc
from ..graph import NAP_FIELDS, NEURON_FIELDS, InstanceInfo
from ..loader import Def, Source
from ..models import Body, SynapseSpec
from ..units import Quantity


@dataclass
class Raw:
    """A raw field value and where it was written."""

    value: Any
    src: Source
    path: tuple

    @property
    def loc(self) -> Loc:
        """File, line and column of the value in its source (for error messages)."""
        return self.src.marks.loc(self.path)


@dataclass
class Frame:
    """One body being elaborated: the top level or a template instance."""

    prefix: str
    src: Source
    body: Body
    path: tuple  # YAML path of the body inside src
    env: dict[str, Quantity]
    chain: tuple[str, ...]
    local: dict[str, dict[str, Def]] = field(default_factory=dict)
    neurons: dict[str, tuple[int, int]] = field(default_factory=dict)  # local name -> (start, count)
    subs: dict[str, InstanceInfo] = field(default_factory=dict)
    info: InstanceInfo | None = None

    @property
    def instance(self) -> str:
        """The instance path ('' at the top level)."""
        return self.prefix[:-1] if self.prefix else ""


@dataclass
class PendingSynapses:
    """A synapse statement whose pairs are known and whose values wait for the neuron table."""

    frame: Frame
    spec: SynapseSpec
    index: int
    pre: np.ndarray
    post: np.ndarray
    g_file: np.ndarray | None
    type_def: Def
    fields: dict[str, Raw]


#: the values of one neuron statement: (neuron fields, NaP fields or None), or None on an error
NeuronValues = tuple[dict[str, float], dict[str, float] | None]
"""The values of one neuron statement: (neuron fields, NaP fields or None), or None after an error."""


@dataclass
class NeuronBlock:
    """Neurons [start, start + n) of one statement, and how to compute their values again."""

    start: int
    n: int
    compute: Callable[[], NeuronValues | None]


@dataclass
class NeuronTable:
    """The neuron columns while they are built (Python lists), one row per neuron."""

    names: list[str] = field(default_factory=list)
    cols: dict[str, list[float]] = field(default_factory=lambda: {f: [] for f in NEURON_FIELDS})
    nap: dict[str, list[float]] = field(default_factory=lambda: {f: [] for f in NAP_FIELDS})
    types: list[str] = field(default_factory=list)
    instances: list[str] = field(default_factory=list)
    locs: list[str] = field(default_factory=list)
    blocks: list[NeuronBlock] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.names)

    def add(
        self,
        names: list[str],
        values: NeuronValues,
        type_name: str,
        instance: str,
        loc: str,
        compute: Callable[[], NeuronValues | None],
    ) -> int:
        """Append one statement's neurons (all with the same values); returns the first index."""
        start, n = len(self.names), len(names)
        vals, nap = values
        self.names.extend(names)
        for f in NEURON_FIELDS:
            self.cols[f].extend([float(vals[f])] * n)
        for f in NAP_FIELDS:
            self.nap[f].extend([float(nap.get(f, np.nan)) if nap else np.nan] * n)
        self.types.extend([type_name] * n)
        self.instances.extend([instance] * n)
        self.locs.extend([loc] * n)
        self.blocks.append(NeuronBlock(start, n, compute))
        return start

    def release(self) -> None:
        """Drop the Python lists of values once :meth:`arrays` has been taken (the blocks stay)."""
        self.cols = {f: [] for f in self.cols}
        self.nap = {f: [] for f in self.nap}

    def arrays(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The neuron and NaP columns as float64 arrays."""
        cols = {f: np.asarray(v, dtype=np.float64) for f, v in self.cols.items()}
        nap = {f: np.asarray(v, dtype=np.float64) for f, v in self.nap.items()}
        return cols, nap


def fill_block(
    cols: dict[str, np.ndarray], nap: dict[str, np.ndarray], block: NeuronBlock, values: NeuronValues
) -> None:
    """Write one block's values into arrays laid out as :meth:`NeuronTable.arrays` makes them."""
    vals, napv = values
    s = slice(block.start, block.start + block.n)
    for f in NEURON_FIELDS:
        cols[f][s] = float(vals[f])
    for f in NAP_FIELDS:
        nap[f][s] = float(napv.get(f, np.nan)) if napv else np.nan
