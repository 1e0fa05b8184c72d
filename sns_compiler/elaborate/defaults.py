"""Defaults and dimensions of the fields a file may write, from the one table in
:mod:`sns_compiler.fields` (kept under these names for the elaborator's builders)."""

from __future__ import annotations

from ..fields import NAP, NEURON, SYNAPSE_KEYS, nap_dims

NEURON_DEFAULTS = {f.name: f.default for f in NEURON.values() if f.default is not None}
NEURON_DIMS = {f.name: f.dim for f in NEURON.values()}
NAP_DIMS = nap_dims()
NAP_DEFAULTS = {
    **{f.name: f.default for f in NAP.values() if f.default is not None},
    **{f.relative: f.relative_default for f in NAP.values() if f.relative},
}
SYN_DIMS = SYNAPSE_KEYS
