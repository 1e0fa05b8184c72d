"""The network file format as pydantic models: the single source of truth for the YAML language.

Quantity fields hold strings such as ``"5 nF"``, ``"-60 mV"`` or an expression over template
parameters (``"2 * k"``, ``"transmission(k=1)"``); they are evaluated, unit-checked and converted
to canonical units (mV, nA, µS, nF, ms) when the network is elaborated, where each error can be
reported at its file position. ``sns schema`` exports the JSON Schema of :class:`NetworkFile`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, field_validator

from .fields import NAP, NAP_STATE, NEURON
from .fields import Field as FieldDecl

Q = Annotated[
    str | float | int,
    Field(
        description="A quantity with its unit, e.g. '5 nF', '-60 mV', '0.1 uS', or an expression "
        "over parameters and design rules, e.g. '2*k', 'transmission(k=1)'."
    ),
]
NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
Name = Annotated[str, Field(pattern=NAME_PATTERN)]


class Strict(BaseModel):
    """Base of every model of the file format: unknown keys are refused, aliases accepted."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class ImportSpec(Strict):
    """Another network file, read once; with ``as`` its definitions are reached as ``alias.name``.
    With ``params: true`` its top-level ``params`` (evaluated in that file) become parameters of
    the importing file too (e.g. tuned values written by a design tool)."""

    path: str
    as_: Name | None = Field(default=None, alias="as")
    params: bool = False


def _field(f: FieldDecl, default: Any = None, relative: bool = False) -> Any:
    """A pydantic field declared by the table in :mod:`.fields` (its default and description)."""
    desc = f.doc if not relative else f"{f.name} relative to the neuron's rest ({f.dim})."
    return Field(default=default, description=desc)


class NaP(Strict):
    """Persistent sodium channel: G_Na·m·h·(E_Na − V), h with τ_h(V), m with τ_m (0: m = m∞(V)).

    z∞(U) = 1/(1 + K_z·exp(S_z·(E_z − U))), τ_h = τ_h,max·h∞·sqrt(K_h·exp(S_h·(E_h − U))),
    m ← m∞ + (m − m∞)·exp(−dt/τ_m). Give the reversal and half-activation points either absolute
    (E_Na, E_m, E_h) or relative to the neuron's rest (dE_Na, dE_m, dE_h). Defaults are
    SNS-Toolbox's; every field is declared in :data:`sns_compiler.fields.NAP`.
    """

    G_Na: Q = Field(description=NAP["G_Na"].doc)
    E_Na: Q | None = _field(NAP["E_Na"])
    dE_Na: Q | None = _field(NAP["E_Na"], relative=True)
    S_m: Q = _field(NAP["S_m"], NAP["S_m"].default)
    E_m: Q | None = _field(NAP["E_m"])
    dE_m: Q | None = _field(NAP["E_m"], relative=True)
    K_m: Q = _field(NAP["K_m"], NAP["K_m"].default)
    S_h: Q = _field(NAP["S_h"], NAP["S_h"].default)
    E_h: Q | None = _field(NAP["E_h"])
    dE_h: Q | None = _field(NAP["E_h"], relative=True)
    K_h: Q = _field(NAP["K_h"], NAP["K_h"].default)
    tau_h_max: Q = _field(NAP["tau_h_max"], NAP["tau_h_max"].default)
    tau_m: Q = _field(NAP["tau_m"], NAP["tau_m"].default)
    tau_m_max: Q = _field(NAP["tau_m_max"], NAP["tau_m_max"].default)


class NeuronType(Strict):
    """A non-spiking leaky integrator: C dV/dt = G_m (E_r − V) + I_syn + I_NaP + I_bias + I_ext."""

    extends: str | None = Field(default=None, description="A neuron type whose fields this one starts from.")
    C: Q | None = _field(NEURON["C"])
    G_m: Q | None = _field(NEURON["G_m"])
    E_r: Q | None = _field(NEURON["E_r"])
    I_bias: Q | None = _field(NEURON["I_bias"])
    R: Q | None = _field(NEURON["R"])
    nap: NaP | None = None
    doc: str | None = None


class SynapseType(Strict):
    """A graded chemical synapse: G = g_max·clip((V_pre − E_lo)/(E_hi − E_lo), 0, 1), I = G·(E_syn − V).

    The reversal is absolute (E_syn) or relative to the postsynaptic rest (dE). The thresholds
    are absolute (E_lo, E_hi) or relative to the presynaptic rest (lo, default 0 mV) with range
    R (default: the presynaptic neuron's R).
    """

    extends: str | None = None
    g_max: Q | None = Field(default=None, description="Maximal conductance (µS) or a design rule.")
    E_syn: Q | None = None
    dE: Q | None = None
    E_lo: Q | None = None
    E_hi: Q | None = None
    lo: Q | None = None
    R: Q | None = None
    doc: str | None = None


class NeuronSpec(Strict):
    """A neuron (or, with ``count``, a group named ``name[0]``..``name[n-1]``) of a type, with overrides."""

    type: str | None = Field(default=None, description="Neuron type; default: the built-in 'nonspiking'.")
    count: StrictInt | None = Field(default=None, ge=1, le=10_000_000)
    C: Q | None = None
    G_m: Q | None = None
    E_r: Q | None = None
    I_bias: Q | None = None
    R: Q | None = None
    V0: Q | None = _field(NEURON["V0"])
    m0: Q | None = _field(NAP_STATE["m0"])
    h0: Q | None = _field(NAP_STATE["h0"])
    nap: NaP | None = None
    doc: str | None = None


class RandomPattern(Strict):
    """Random wiring: ``fan_in`` presynaptic neurons per postsynaptic one, or each pair with
    probability ``p``. Without ``seed``, the seed derives from the network's root seed and the
    instance path (every instance of a template is wired differently, and reproducibly); an
    explicit seed (an integer, or an expression over template parameters) is used as given."""

    fan_in: StrictInt | None = Field(default=None, ge=1, le=10_000_000)
    p: StrictFloat | None = Field(default=None, ge=0.0, le=1.0)
    seed: Annotated[StrictInt, Field(ge=0, lt=2**64)] | str | None = Field(
        default=None,
        description="A seed (0 ≤ seed < 2^64) or an expression over parameters, e.g. 'seed'; "
        "default: derived from the root seed and the instance path.",
    )
    allow_self: StrictBool = False


class Pattern(Strict):
    """How a synapse statement connects groups. Exactly one key."""

    one_to_one: StrictBool | None = None
    all_to_all: StrictBool | None = None
    pairs: list[tuple[StrictInt, StrictInt]] | None = Field(
        default=None, description="Explicit (pre, post) indices."
    )
    random: RandomPattern | None = None
    file: str | None = Field(
        default=None,
        description="A .npy or .csv array of (pre, post) index rows, optionally a third column g_max in µS.",
    )


class SynapseSpec(Strict):
    """A synapse statement: from a neuron, group or ``instance.port`` to another, of a type."""

    from_: str = Field(alias="from")
    to: str
    type: str
    name: Name | None = None
    g_max: Q | None = None
    E_syn: Q | None = None
    dE: Q | None = None
    E_lo: Q | None = None
    E_hi: Q | None = None
    lo: Q | None = None
    R: Q | None = None
    pattern: Literal["one_to_one", "all_to_all"] | Pattern | None = None


class ParamSpec(Strict):
    """A template parameter: a default (whose unit fixes the dimension) or an explicit dimension."""

    default: Q | None = None
    dim: str | None = Field(default=None, description="Dimension name: voltage, current, conductance, ...")
    min: Q | None = None
    max: Q | None = None
    doc: str | None = None


class PortSpec(Strict):
    """A port: the neuron (or group, or a sub-instance's port) it stands for, and its direction."""

    dir: Literal["in", "out", "inout"] = "inout"
    neuron: str
    doc: str | None = None


class InstanceSpec(Strict):
    """An instance of a template, with parameter values (expressions in the enclosing scope)."""

    template: str
    params: dict[str, Q] = Field(default_factory=dict)
    doc: str | None = None


class Body(Strict):
    """What a template or network contains."""

    neuron_types: dict[Name, NeuronType] = Field(default_factory=dict)
    synapse_types: dict[Name, SynapseType] = Field(default_factory=dict)
    neurons: dict[Name, NeuronSpec] = Field(default_factory=dict)
    synapses: list[SynapseSpec] = Field(default_factory=list)
    instances: dict[Name, InstanceSpec] = Field(default_factory=dict)


class Template(Body):
    """A reusable subnetwork with typed parameters and declared ports."""

    doc: str | None = None
    params: dict[Name, ParamSpec | str | float | int] = Field(default_factory=dict)
    ports: dict[Name, PortSpec | str] = Field(default_factory=dict)


class InputSpec(Strict):
    """An external input channel: injects ``scale × value`` (nA) into each target neuron."""

    targets: list[str] = Field(min_length=1)
    scale: Q = "1 nA"
    doc: str | None = None


class StimulusSpec(Strict):
    """A stimulus on an input channel (values are multiplied by the channel's scale)."""

    input: str
    kind: Literal["constant", "step", "pulse", "ramp", "sine", "csv"]
    value: Q | None = Field(default=None, description="constant/step/pulse value (dimensionless or nA).")
    start: Q | None = Field(default=None, description="Onset time (ms).")
    stop: Q | None = Field(default=None, description="End time (ms); default: never.")
    width: Q | None = None
    period: Q | None = None
    amplitude: Q | None = None
    offset: Q | None = None
    frequency: Q | None = None
    phase: Q | None = None
    slope: Q | None = Field(default=None, description="Ramp slope per ms.")
    file: str | None = None
    column: str | None = None


class SimulationSpec(Strict):
    """Run settings stored with the network: the time step and the run length (default values of
    ``sns run``; the command line overrides them)."""

    dt: Q = "0.1 ms"
    duration: Q | None = None


class NetworkFile(Body):
    """One network file: definitions, a network (neurons, synapses, instances), I/O and stimuli."""

    version: Literal[1] = Field(description="File-format version; must be 1.")
    doc: str | None = None
    seed: StrictInt = Field(
        default=0,
        ge=0,
        lt=2**64,
        description="Root seed of the random patterns that give no seed of their own.",
    )
    imports: list[str | ImportSpec] = Field(default_factory=list)
    params: dict[Name, ParamSpec | str | float | int] = Field(default_factory=dict)
    templates: dict[Name, Template] = Field(default_factory=dict)
    inputs: dict[Name, InputSpec] = Field(default_factory=dict)
    record: list[str] = Field(default_factory=list, description="Neuron name patterns to record (glob).")
    stimuli: list[StimulusSpec] = Field(default_factory=list)
    simulation: SimulationSpec | None = None

    @field_validator("version", mode="before")
    @classmethod
    def _version_int(cls, v: Any) -> Any:
        if type(v) is not int:  # not true, 1.0 or '1'
            raise ValueError(f"found {v!r}, not the integer 1")
        return v

    @field_validator("imports", mode="before")
    @classmethod
    def _imports_list(cls, v: Any) -> Any:
        if isinstance(v, dict):
            return [{"path": p, "as": a} for a, p in v.items()]
        return v


def json_schema() -> dict[str, Any]:
    """JSON Schema for network files (for the yaml-language-server)."""
    schema = NetworkFile.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "sns-compiler network file"
    return schema
