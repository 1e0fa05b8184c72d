"""One declaration per model field: dimension, default, bounds, graph column and kernel row.

Everything that reads a neuron, NaP or synapse field takes it from here: the pydantic models
(defaults and descriptions, :mod:`.models`), the elaborator's unit and bound checks
(:mod:`.elaborate`), the graph's columns and units (:mod:`.graph`), the compiler's packing and
``.snsc`` validation (:mod:`.compiler`) and the kernel's row constants (:mod:`.kernel`). Adding a
field is one :class:`Field` line in the table it belongs to (plus the code that uses its value).

Units are canonical: mV, nA, µS, nF, ms. ``row`` is the field's row in the packed kernel array
(``nrn`` (4, N) for neurons, ``nap_par`` (11, n_nap) for NaP); ``None`` when the kernel does not
read it as a row of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "Field",
    "NAP",
    "NAP_ROWS",
    "NAP_ROW_NAMES",
    "NAP_STATE",
    "NEURON",
    "NRN_ROWS",
    "NRN_ROW_NAMES",
    "SYNAPSE",
    "bound_problem",
    "field_description",
]


@dataclass(frozen=True)
class Field:
    """One model field.

    ``dim`` is a dimension name of :data:`sns_compiler.units.DIMENSIONS`; ``default`` the value a
    file gets when it omits the field, as written in a file (``None``: required or derived);
    ``lower``/``upper`` bounds in canonical units (``strict``: the lower bound is excluded);
    ``expected`` the expected-part of the message when a bound is violated, ``found``: whether
    that message shows the value found; ``relative`` names the field's rest-relative spelling
    (``dE_Na`` for ``E_Na``) and ``relative_default`` its default.
    """

    name: str
    dim: str
    unit: str
    default: str | float | None = None
    lower: float | None = None
    upper: float | None = None
    strict: bool = False
    expected: str = ""
    found: bool = False
    relative: str | None = None
    relative_default: str | None = None
    doc: str = ""

    def check(self, value: float) -> str | None:
        """The message for a value outside the bounds, or None."""
        return bound_problem(self, value)


#: neuron columns of the graph (in this order); V0 defaults to the neuron's E_r
NEURON: dict[str, Field] = {
    f.name: f
    for f in (
        Field("C", "capacitance", "nF", "5 nF", 0.0, strict=True, found=True,
              expected="a positive capacitance", doc="Membrane capacitance (nF); default 5 nF."),
        Field("G_m", "conductance", "uS", "1 uS", 0.0, strict=True, found=True,
              expected="a positive conductance", doc="Leak conductance (µS); default 1 uS."),
        Field("E_r", "voltage", "mV", "-60 mV", doc="Resting potential (mV); default -60 mV."),
        Field("I_bias", "current", "nA", "0 nA", doc="Tonic current (nA); default 0 nA."),
        Field("R", "voltage", "mV", "20 mV", 0.0, strict=True, found=True,
              expected="a positive voltage", doc="Operating range above rest (mV); default 20 mV."),
        Field("V0", "voltage", "mV", None, doc="Initial potential (mV); default E_r."),
    )
}  # fmt: skip
"""Neuron parameters (the graph's neuron columns, in this order): C, G_m, E_r, I_bias, R, V0, with
dimension, canonical unit, default and bounds; V0 defaults to the neuron's E_r."""

#: rows of the packed neuron array ``nrn``: C, G_m, G_m·E_r (derived), I_bias
NRN_ROW_NAMES = ("C", "G_m", "G_m*E_r", "I_bias")
"""Rows of the compiled neuron array ``nrn``: C [nF], G_m [µS], G_m·E_r [nA] (derived), I_bias
[nA]."""
NRN_C, NRN_GM, NRN_GMER, NRN_IBIAS = range(len(NRN_ROW_NAMES))
"""Row indices of ``nrn`` (NRN_C, NRN_GM, NRN_GMER, NRN_IBIAS)."""
NRN_ROWS = len(NRN_ROW_NAMES)
"""Number of rows of ``nrn``."""

#: persistent-sodium parameters, in the row order of ``nap_par``
NAP: dict[str, Field] = {
    f.name: f
    for f in (
        Field("G_Na", "conductance", "uS", None, 0.0, expected="a non-negative conductance",
              doc="Maximal conductance (µS), or a rule such as 'nap_rest_at_R()'."),
        Field("E_Na", "voltage", "mV", None, relative="dE_Na", relative_default="110 mV",
              doc="Sodium reversal (mV), absolute; or dE_Na relative to rest (default 110 mV)."),
        Field("S_m", "per_voltage", "1/mV", "0.05 /mV", doc="Activation slope (1/mV)."),
        Field("E_m", "voltage", "mV", None, relative="dE_m", relative_default="20 mV",
              doc="Half-activation (mV), absolute; or dE_m relative to rest (default 20 mV)."),
        Field("K_m", "dimensionless", "", 1.0, 0.0, strict=True, expected="a positive number",
              doc="Activation sigmoid factor."),
        Field("S_h", "per_voltage", "1/mV", "-0.05 /mV", doc="Inactivation slope (1/mV)."),
        Field("E_h", "voltage", "mV", None, relative="dE_h", relative_default="0 mV",
              doc="Half-inactivation (mV), absolute; or dE_h relative to rest (default 0 mV)."),
        Field("K_h", "dimensionless", "", 0.5, 0.0, strict=True, expected="a positive number",
              doc="Inactivation sigmoid factor."),
        Field("tau_h_max", "time", "ms", "300 ms", 0.0, strict=True,
              expected="a positive time such as '300 ms'", doc="Maximal inactivation time constant (ms)."),
        Field("tau_m", "time", "ms", "0 ms", 0.0, expected="a non-negative time such as '2 ms'",
              doc="Activation time constant (ms), constant; 0 ms: m = m∞(V) at once (the default)."),
        Field("tau_m_max", "time", "ms", "0 ms", 0.0, expected="a non-negative time such as '2 ms'",
              doc="Voltage-dependent activation time constant τ_m = τ_m,max·m∞·√(K_m·exp(S_m·(E_m − V))) "
              "(ms), the form of τ_h (as AnimatLab integrates m); 0 ms: not used."),
    )
}  # fmt: skip
"""Persistent-sodium (NaP) parameters, in the row order of the compiled ``nap_par``, with
dimension, unit, default and bounds."""
NAP_ROW_NAMES = tuple(NAP)
"""Row names of ``nap_par`` (the keys of ``NAP``)."""
(NAP_G, NAP_E, NAP_SM, NAP_EM, NAP_KM, NAP_SH, NAP_EH, NAP_KH, NAP_TAU, NAP_TAUM,
 NAP_TAUMMAX) = range(len(NAP_ROW_NAMES))
"""Row indices of ``nap_par``, one per NaP parameter in ``NAP`` order."""
#: rows of the kernel's NaP parameter array
NAP_ROWS = len(NAP_ROW_NAMES)
"""Number of rows of the kernel's NaP parameter array ``nap_par``."""
#: format-2 ``.snsc`` files hold the first 9 rows (no tau_m), format 3 the first 10 (no tau_m_max)
NAP_ROWS_V2 = 9
"""Rows of ``nap_par`` in a format-2 ``.snsc`` (no tau_m)."""
NAP_ROWS_V3 = 10
"""Rows of ``nap_par`` in a format-3 ``.snsc`` (no tau_m_max)."""

#: initial gate states of a NaP neuron, given on the neuron beside V0 (NaN: steady state at V0)
NAP_STATE: dict[str, Field] = {
    f.name: f
    for f in (
        Field("m0", "dimensionless", "", None, 0.0, 1.0, found=True, expected="a number from 0 to 1",
              doc="Initial NaP activation m (0..1); default m∞(V0)."),
        Field("h0", "dimensionless", "", None, 0.0, 1.0, found=True, expected="a number from 0 to 1",
              doc="Initial NaP inactivation h (0..1); default h∞(V0)."),
    )
}  # fmt: skip
"""Initial NaP gate states m0, h0 (0..1), written on the neuron beside V0; NaN in the graph means
the steady state at V0."""

#: synapse columns of the graph: g_max, absolute E_syn, E_lo, E_hi (the file's dE, lo and R are
#: relative spellings resolved by the elaborator)
SYNAPSE: dict[str, Field] = {
    f.name: f
    for f in (
        Field("g_max", "conductance", "uS", None, 0.0, expected="a non-negative conductance",
              doc="Maximal conductance (µS) or a design rule."),
        Field("E_syn", "voltage", "mV", None, relative="dE", doc="Reversal (mV), absolute."),
        Field("E_lo", "voltage", "mV", None, relative="lo", relative_default="0 mV",
              doc="Lower threshold (mV), absolute; or lo relative to the presynaptic rest."),
        Field("E_hi", "voltage", "mV", None, relative="R", doc="Upper threshold (mV), absolute."),
    )
}  # fmt: skip
"""Synapse parameters (the graph's synapse columns): g_max [µS], absolute E_syn, E_lo, E_hi [mV];
the file's relative spellings dE, lo and R are resolved by the elaborator."""
#: the dimension of every synapse key a file may write
SYNAPSE_KEYS = {"g_max": "conductance", "E_syn": "voltage", "dE": "voltage", "E_lo": "voltage",
                "E_hi": "voltage", "lo": "voltage", "R": "voltage"}  # fmt: skip
"""Dimension of every synapse key a file may write (absolute and relative spellings)."""
#: rows of ``syn_w`` (g_max, g_max·E_syn) and of ``cls_par`` (E_lo, 1/(E_hi − E_lo))
SYN_G, SYN_GE = 0, 1
"""Rows of the compiled ``syn_w``: g_max [µS] (SYN_G) and g_max·E_syn [nA] (SYN_GE)."""
CLS_LO, CLS_INV_RANGE = 0, 1
"""Rows of the compiled ``cls_par``: E_lo [mV] (CLS_LO) and 1/(E_hi − E_lo) [1/mV] (CLS_INV_RANGE)."""


def bound_problem(f: Field, value: float) -> str | None:
    """The message for ``value`` (canonical units) outside ``f``'s bounds, or None."""
    low_bad = f.lower is not None and (value <= f.lower if f.strict else value < f.lower)
    high_bad = f.upper is not None and value > f.upper
    if not (low_bad or high_bad):
        return None
    if f.upper is not None:
        text = f"'{f.name}' must lie in [{f.lower:g}, {f.upper:g}]"
    else:
        text = f"'{f.name}' must be {'>' if f.strict else '≥'} {f.lower:g}"
    if f.found:
        unit = {"uS": "µS"}.get(f.unit, f.unit)
        text += f", found {value:g}" + (f" {unit}" if unit else "")
    return text


def field_description(f: Field) -> str:
    """The description the JSON Schema shows for a field."""
    return f.doc


def nap_dims() -> dict[str, str]:
    """Dimension of every NaP key a file may write (absolute and relative spellings)."""
    out: dict[str, Any] = {}
    for f in NAP.values():
        out[f.name] = f.dim
        if f.relative:
            out[f.relative] = f.dim
    return out


#: canonical display unit of every graph column
UNITS: dict[str, str] = {
    **{f.name: f.unit for f in NEURON.values()},
    **{f.name: f.unit for f in NAP.values()},
    **{f.name: f.unit for f in NAP_STATE.values()},
    **{f.name: f.unit for f in SYNAPSE.values()},
}
"""Canonical display unit of every graph column (neuron, NaP, gate state and synapse fields)."""
