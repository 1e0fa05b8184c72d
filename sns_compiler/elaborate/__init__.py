"""Elaboration: instantiate templates, evaluate quantities and rules, flatten to a NetworkGraph.

Every quantity is evaluated by the safe evaluator (:mod:`sns_compiler.expr`) in the scope of the
body where it is written (:meth:`.scope.Scopes.env_of`), unit-checked, and converted to canonical
units. Errors are collected and reported together, each at its file position, with the
instantiation chain.

Modules: :mod:`.results` (the model of results: frames, the neuron table, pending synapse
statements), :mod:`.builders` (one registered builder per statement and pattern kind),
:mod:`.quantities`, :mod:`.scope`, :mod:`.references`, :mod:`.synapses`, :mod:`.network_io`,
:mod:`.seeds`, and :mod:`.core` (the Elaborator that runs them). ``docs/architecture.md``
describes the pipeline and how to add a statement kind, a field or a front end.
"""

from __future__ import annotations

from .builders import PATTERNS, STATEMENTS, pattern, statement
from .core import Elaborator, elaborate, elaborate_source, split_overrides
from .defaults import NAP_DEFAULTS, NAP_DIMS, NEURON_DEFAULTS, NEURON_DIMS, SYN_DIMS
from .network_io import STIM_DIMS
from .results import Frame, NeuronTable, PendingSynapses, Raw
from .scope import BUILTIN_NEURON

__all__ = [
    "BUILTIN_NEURON",
    "NAP_DEFAULTS",
    "NAP_DIMS",
    "NEURON_DEFAULTS",
    "NEURON_DIMS",
    "PATTERNS",
    "STATEMENTS",
    "STIM_DIMS",
    "SYN_DIMS",
    "Elaborator",
    "Frame",
    "NeuronTable",
    "PendingSynapses",
    "Raw",
    "elaborate",
    "elaborate_source",
    "pattern",
    "split_overrides",
    "statement",
]
