"""The AnimatLab element model: what the importer reads from a file, in AnimatLab's own terms.

Both file formats (the standalone simulation ``.asim`` and the GUI project ``.aproj``) are read
into these classes; values are converted to the units the AnimatLab simulator works in (mV, ms,
µS, nA, s for stimulus and simulation times, A for stimulus currents), so that the mapping to the
project's language does not depend on the format.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...errors import Loc


@dataclass
class Element:
    """Any AnimatLab element: its kind (for the coverage report), name, ID and file position."""

    kind: str
    name: str
    id: str
    loc: Loc
    #: positions of the element's reference fields (e.g. 'target' → its <TargetID>), for errors
    field_locs: dict[str, Loc] = field(default_factory=dict, kw_only=True)

    def at(self, key: str) -> Loc:
        """The position of the field ``key``, else of the element."""
        return self.field_locs.get(key, self.loc)

    def label(self) -> str:
        """``'Name' (ID …)`` as the coverage report names an element."""
        return f"'{self.name}' (ID {self.id})" if self.id else f"'{self.name}'"


@dataclass
class Neuron(Element):
    """An integrate-and-fire (non-spiking) neuron of AnimatLab's IntegrateFireSim module.

    Units: mV, ms, nA, µS (``gmax_ca`` per unit Size, as AnimatLab stores it).
    """

    enabled: bool = True
    resting_mV: float = -60.0
    size: float = 1.0
    time_const_ms: float = 5.0
    tonic_nA: float = 0.0
    noise_mV: float = 0.0
    initial_thresh_mV: float = 50.0
    gmax_ca: float = 0.0
    m_mid_mV: float = -40.0
    m_slope: float = 0.05
    m_tau_ms: float = 2.0
    h_mid_mV: float = -60.0
    h_slope: float = -0.05
    h_tau_ms: float = 300.0
    init_at_bottom: bool = True
    ion_channels: int = 0
    subsystem: tuple[str, ...] = ()


@dataclass
class SynapseType(Element):
    """A synapse type; ``syn_kind`` is 'nonspiking', 'spiking' or 'electrical' (mV, µS)."""

    syn_kind: str = "nonspiking"
    equil_mV: float = 0.0
    amp_uS: float = 0.0
    thresh_mV: float = -60.0
    saturate_mV: float = -40.0


@dataclass
class Connection(Element):
    """A connexion (synapse) from a source to a target neuron, of a synapse type."""

    source_id: str = ""
    target_id: str = ""
    type_id: str = ""
    type_code: int | None = None  # 0 spiking, 1 non-spiking, 2 electrical (asim), None (aproj)
    delay_ms: float = 0.0
    subsystem: tuple[str, ...] = ()


@dataclass
class NeuralModule(Element):
    """A neural module of an organism; ``module_type`` is AnimatLab's type name."""

    module_type: str = ""
    organism: str = ""
    time_step_s: float = 0.0
    ca_equil_mV: float = 200.0
    flags: dict[str, bool] = field(default_factory=dict)  # TTX, Cd, HH
    neurons: list[Neuron] = field(default_factory=list)
    synapse_types: dict[str, SynapseType] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)


@dataclass
class Stimulus(Element):
    """An external stimulus; current stimuli in A, times in s (AnimatLab's units)."""

    stim_type: str = "Current"  # AnimatLab's stimulus class
    current_type: str = "Tonic"  # Tonic, Repetitive, Burst
    enabled: bool = True
    always_active: bool = False
    target_id: str = ""
    start_s: float = 0.0
    end_s: float = 0.0
    cycle_on_s: float = 0.0
    cycle_off_s: float = 0.0
    burst_on_s: float = 0.0
    burst_off_s: float = 0.0
    current_on_A: float = 0.0
    current_off_A: float = 0.0
    current_burst_off_A: float = 0.0
    equation: str | None = None
    equation_form: str = "postfix"  # .asim stores postfix, .aproj the GUI's infix


@dataclass
class ChartColumn(Element):
    """A data column of a chart: what it records (``data_type``) of which element."""

    chart: str = ""
    data_type: str = ""
    target_id: str = ""


@dataclass
class Project:
    """Everything read from one AnimatLab file, in AnimatLab's terms and units.

    Attributes:
        path: the file.
        fmt: ``"asim"`` (standalone simulation) or ``"aproj"`` (GUI project).
        physics_step_s: the physics time step (s).
        end_time_s: the simulation's end (s), or None when the file sets none.
        modules: the neural modules of every organism.
        stimuli: the external stimuli.
        columns: the data columns of the charts (what is recorded).
        others: every other element (bodies, joints, adapters, ...), for the coverage report.
        known_ids: the IDs of every element of the file, to tell a dangling reference from one
            to an element that is not imported.
        charts_in_file: False for a GUI project, which keeps its charts in separate files.
    """

    path: str
    fmt: str  # 'asim' or 'aproj'
    physics_step_s: float = 0.0
    end_time_s: float | None = None
    modules: list[NeuralModule] = field(default_factory=list)
    stimuli: list[Stimulus] = field(default_factory=list)
    columns: list[ChartColumn] = field(default_factory=list)
    others: list[Element] = field(default_factory=list)  # bodies, joints, adapters, ...
    known_ids: set[str] = field(default_factory=set)
    charts_in_file: bool = True
