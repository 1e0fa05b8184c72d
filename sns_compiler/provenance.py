"""Provenance of a compiled network, and value-only changes for parameter sweeps.

A :class:`sns_compiler.compiler.CompiledNetwork` compiled in this process keeps a
:class:`Provenance`: for each synapse (in the kernel's CSR order) the statement it came from, the
CSR permutation, every instance's parameter values and the ``--param`` values it was built with.
:func:`apply_values` uses it to change parameter values without building the network again:

```python
net = sns.compile_file("networks/simroach2/simroach2.yaml")
for k in ("0.5", "1", "2"):
    variant = apply_values(net, {"leg_L1.ctr.k": k})     # an instance's parameter
    ...
faster = apply_values(net, {"tau_scale": "2"})           # a root parameter
```

When the structure cannot depend on the changed values (every neuron, pair and activation class
stays; no random pattern's seed changes), only the values are evaluated again (every parameter
scope, neuron and synapse statement, in the order of the first run, with parsed expressions
cached) and the arrays compiled from them; otherwise the network is elaborated again from the
loaded files. Either way the result is bit-identical to compiling the files with those
parameters (``tests/test_provenance.py``); ``result.provenance.how`` says which path was taken.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import SNSError

if TYPE_CHECKING:
    from .compiler import CompiledNetwork
    from .graph import NetworkGraph

__all__ = ["Provenance", "apply_values"]


@dataclass
class Provenance:
    """Where a compiled network's synapses and values came from (kept in memory, not saved).

    ``syn_stmt[k]`` is the statement of synapse ``k`` (kernel CSR order; an index into
    ``stmt_locs`` "file:line:col" and ``stmt_instances``, the instance path of the body the
    statement is written in, '' at the top level); ``csr_order[k]`` is the graph synapse that
    became synapse ``k`` (``syn_w[:, k]`` holds ``graph.syn[...][csr_order[k]]``);
    ``instance_params`` every instance's parameter values (text with units); ``params`` the
    ``--param`` values the network was built with; ``how`` is "elaborated" or "values"
    (:func:`apply_values`), ``why`` the reason a value change needed a new elaboration.
    """

    syn_stmt: np.ndarray
    stmt_locs: list[str]
    stmt_instances: list[str]
    csr_order: np.ndarray
    instance_params: dict[str, dict[str, str]]
    params: dict[str, str] = field(default_factory=dict)
    graph: NetworkGraph | None = field(default=None, repr=False)
    how: str = "elaborated"
    why: str = ""

    def forget(self) -> None:
        """Drop the graph and the elaborator behind it (memory of the order of the network's
        own arrays); the statement, permutation and parameter records stay, value changes with
        :func:`apply_values` are then refused."""
        self.graph = None

    def statement_of(self, k: int) -> str:
        """'file:line:col' of the statement synapse ``k`` (CSR order) came from."""
        return self.stmt_locs[int(self.syn_stmt[k])]


def _text(v: Any) -> str:
    return v if isinstance(v, str) else repr(float(v))


def apply_values(net: CompiledNetwork, params: Mapping[str, Any]) -> CompiledNetwork:
    """``net`` with parameter values changed, bit-identical to compiling the files with them.

    Only values are evaluated again when the structure cannot change; otherwise the loaded
    files are elaborated again (``result.provenance.how`` says which, ``why`` the reason).

    Args:
        net: a network compiled from its files in this process (it carries its provenance).
        params: ``NAME`` → value for a root parameter, ``inst.path.NAME`` → value for an
            instance's (strings with units, as in a file; a number is a plain, dimensionless
            value). The other values stay those ``net`` was built with.

    Returns:
        A new compiled network; ``net`` is not changed.

    Raises:
        SNSError: ``net`` has no provenance (it was loaded from a .snsc), or a value is wrong
            (an unknown name, a wrong dimension, a bound crossed), exactly as compiling the
            files with these values would report it.
    """
    from .compiler import compile_graph
    from .elaborate.core import Elaborator

    prov = net.provenance
    el = prov.graph.elaborator if prov is not None and prov.graph is not None else None
    if prov is None or el is None:
        raise SNSError.at(
            None,
            "this network has no provenance to change values with (it was loaded from a .snsc)",
            "a network compiled from its files in this process (sns_compiler.compile_file)",
        )
    merged = {**prov.params, **{k: _text(v) for k, v in params.items()}}
    compact = bool(net.meta.get("compact", False))
    with el.lock:  # the scopes are rewritten in place: one change at a time per network
        graph = el.revalue(merged, prov.graph)
    if isinstance(graph, str):
        why = graph
        graph = Elaborator(el.loader, el.root, merged).run()
        out = compile_graph(graph, compact)
        assert out.provenance is not None
        out.provenance.how, out.provenance.why = "elaborated", why
        return out
    out = compile_graph(graph, compact)
    assert out.provenance is not None
    out.provenance.how = "values"
    return out
