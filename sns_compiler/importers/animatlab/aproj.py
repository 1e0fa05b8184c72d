"""Reading an AnimatLab GUI project (``.aproj``) into the element model.

A project stores the nervous system as the GUI's diagram: subsystem nodes holding neuron nodes and
synapse links, the synapse types in the neural module's node, and every quantity as a scaled
``Value``/``Scale``/``Actual`` triple (:mod:`.values`). The numbers are converted to the units the
simulator file would hold (the GUI's own conversion when it writes an ``.asim``: mV, ms, µS, nA for
neurons and synapses, s and A for stimuli).
"""

from __future__ import annotations

from ...errors import SNSError
from .asim import body_elements
from .model import Connection, Element, NeuralModule, Neuron, Project, Stimulus, SynapseType
from .values import boolean, field_locs, loc_of, scaled
from .xmlread import XNode

MV, MS, US, NA, SI = -3, -3, -6, -9, 0
_IF = "IntegrateFireGUI."
_CURRENTS = {"TonicCurrent": "Tonic", "RepetitiveCurrent": "Repetitive", "BurstCurrent": "Burst"}


def _cls(node: XNode) -> str:
    return node.text_of("ClassName") or ""


def _id(node: XNode) -> str:
    return (node.text_of("ID") or "").strip().lower()


def _neuron(n: XNode, f: str, subsystem: tuple[str, ...]) -> Neuron:
    def q(tag: str, power: int, default: float | None = None, owner: XNode = n) -> float:
        return scaled(owner.child(tag), f, power, default, owner, tag)

    neuron = Neuron(
        "neuron",
        n.text_of("Text") or "",
        _id(n),
        loc_of(n, f),
        enabled=boolean(n.child("Enabled"), f, True),
        resting_mV=q("RestingPotential", MV),
        size=q("RelativeSize", SI, 1.0),
        time_const_ms=q("TimeConstant", MS),
        initial_thresh_mV=q("InitialThreshold", MV, 0.0),
        gmax_ca=q("MaxCaConductance", US, 0.0),
        init_at_bottom=boolean(n.child("InitAtBottom"), f, True),
        tonic_nA=q("TonicStimulus", NA, 0.0),
        noise_mV=q("TonicNoise", MV, 0.0),
        subsystem=subsystem,
    )
    act, deact = n.child("CaActivation"), n.child("CaDeactivation")
    if act is not None:
        neuron.m_mid_mV = q("MidPoint", MV, owner=act)
        neuron.m_slope = q("Slope", SI, owner=act)
        neuron.m_tau_ms = q("TimeConstant", MS, owner=act)
    if deact is not None:
        neuron.h_mid_mV = q("MidPoint", MV, owner=deact)
        neuron.h_slope = q("Slope", SI, owner=deact)
        neuron.h_tau_ms = q("TimeConstant", MS, owner=deact)
    channels = n.child("IonChannels")
    neuron.ion_channels = len(channels.children) if channels is not None else 0
    return neuron


def _walk_subsystem(
    sub: XNode, f: str, path: tuple[str, ...], mod: NeuralModule | None, proj: Project
) -> None:
    nodes = sub.child("Nodes")
    for n in nodes.all("Node") if nodes is not None else []:
        cls = _cls(n)
        text = n.text_of("Text") or ""
        if cls.endswith("Nodes.Subsystem"):
            _walk_subsystem(n, f, path + (text,), mod, proj)
        elif cls.startswith(_IF + "DataObjects.Behavior.Neurons.") and mod is not None:
            mod.neurons.append(_neuron(n, f, path))
        elif "Adapter" in cls:
            proj.others.append(
                Element("adapter (" + cls.rsplit(".", 1)[-1] + ")", text, _id(n), loc_of(n, f))
            )
        elif cls.endswith(("Nodes.Joint", "Nodes.RigidBody")):
            proj.others.append(Element(f"body node ({cls.rsplit('.', 1)[-1]})", text, _id(n), loc_of(n, f)))
        else:
            kind = "neuron of another module" if ".Neurons." in cls else "diagram node"
            proj.others.append(Element(f"{kind} ({cls.rsplit('.', 1)[-1]})", text, _id(n), loc_of(n, f)))
    links = sub.child("Links")
    for link in links.all("Link") if links is not None else []:
        cls = _cls(link)
        if cls == _IF + "DataObjects.Behavior.Synapse" and mod is not None:
            mod.connections.append(
                Connection(
                    "synapse",
                    link.text_of("Text") or link.text_of("UserText") or "synapse",
                    _id(link),
                    loc_of(link, f),
                    source_id=(link.text_of("OriginID") or "").lower(),
                    target_id=(link.text_of("DestinationID") or "").lower(),
                    type_id=(link.text_of("SynapticTypeID") or "").lower(),
                    delay_ms=scaled(link.child("ConductionDelay"), f, MS, 0.0),
                    subsystem=path,
                    field_locs=field_locs(
                        link, f, source="OriginID", target="DestinationID", type="SynapticTypeID"
                    ),
                )
            )
        else:
            short = cls.rsplit(".", 1)[-1] or "link"
            kind = "adapter link" if "Adapter" in cls else f"link ({short})"
            proj.others.append(Element(kind, link.text_of("Text") or short, _id(link), loc_of(link, f)))


def _module(node: XNode, f: str, organism: str) -> NeuralModule:
    cls = _cls(node)
    if cls == _IF + "DataObjects.Behavior.NeuralModule":
        mtype, name = "IntegrateFireSimModule", "IntegrateFireSim"
    elif cls.endswith("Behavior.PhysicsModule"):
        mtype, name = "PhysicsNeuralModule", "PhysicsModule"
    else:
        mtype, name = cls, cls.split(".", 1)[0] or "module"
    mod = NeuralModule(
        "neural module",
        name,
        _id(node),
        loc_of(node, f),
        module_type=mtype,
        organism=organism,
        time_step_s=scaled(node.child("TimeStep"), f, SI, 0.0),
    )
    if mtype != "IntegrateFireSimModule":
        return mod
    mod.ca_equil_mV = scaled(node.child("CaEquilibriumPotential"), f, MV, 200.0)
    mod.flags = {k: boolean(node.child(k), f, False) for k in ("TTX", "Cd", "HH")}
    types = node.child("SynapseTypes")
    for st in types.children if types is not None else []:
        cls = _cls(st).rsplit(".", 1)[-1]
        kind = {"NonSpikingChemical": "nonspiking", "SpikingChemical": "spiking", "Electrical": "electrical"}
        t = SynapseType(
            "synapse type",
            st.text_of("Name") or "",
            _id(st),
            loc_of(st, f),
            syn_kind=kind.get(cls, cls.lower()),
        )
        if t.syn_kind == "nonspiking":
            t.equil_mV = scaled(st.child("EquilibriumPotential"), f, MV, None, st, "EquilibriumPotential")
            t.amp_uS = scaled(st.child("MaxSynapticConductance"), f, US, None, st, "MaxSynapticConductance")
            t.thresh_mV = scaled(st.child("PreSynapticThreshold"), f, MV, None, st, "PreSynapticThreshold")
            t.saturate_mV = scaled(
                st.child("PreSynapticSaturationLevel"), f, MV, None, st, "PreSynapticSaturationLevel"
            )
        mod.synapse_types[t.id] = t
    return mod


def _stimulus(s: XNode, f: str) -> Stimulus:
    cls = _cls(s).rsplit(".", 1)[-1]

    def q(tag: str, default: float = 0.0) -> float:
        return scaled(s.child(tag), f, SI, default)

    is_eq = (s.text_of("ValueType") or "").lower() == "equation"
    eq = s.text_of("Equation") if is_eq else None
    return Stimulus(
        "stimulus",
        s.text_of("Name") or "",
        _id(s),
        loc_of(s, f),
        stim_type="Current" if cls in _CURRENTS else cls,
        current_type=_CURRENTS.get(cls, cls),
        enabled=boolean(s.child("Enabled"), f, True),
        always_active=boolean(s.child("AlwaysActive"), f, False),
        target_id=(s.text_of("NodeID") or "").lower(),
        start_s=q("StartTime"),
        end_s=q("EndTime"),
        cycle_on_s=q("CycleOnDuration"),
        cycle_off_s=q("CycleOffDuration"),
        burst_on_s=q("BurstOnDuration"),
        burst_off_s=q("BurstOffDuration"),
        current_on_A=q("CurrentOn", 10e-9),
        current_off_A=q("CurrentOff"),
        current_burst_off_A=q("CurrentBurstOff"),
        equation=eq if eq else None,
        equation_form="infix",
        field_locs=field_locs(s, f, target="NodeID"),
    )


def read_aproj(root: XNode, f: str) -> Project:
    """Read a parsed GUI project (``.aproj``) into the element model.

    Every ``Value``/``Scale`` quantity is converted to the unit the AnimatLab simulator uses
    (mV, ms, µS, nA for neurons and synapses; s and A for stimuli and the simulation).

    Args:
        root: the ``<Project>`` element.
        f: the file name, for positions in messages.

    Returns:
        The :class:`Project` (charts are not in a project file: ``charts_in_file`` is False).

    Raises:
        SNSError: at its position, for a missing ``<Simulation>`` or ``<Environment>``, or a
            malformed or missing value.
    """
    sim = root.child("Simulation")
    if sim is None:
        raise SNSError.at(loc_of(root, f), "<Project> has no <Simulation>", "an AnimatLab project (.aproj)")
    proj = Project(f, "aproj", charts_in_file=False)
    env = sim.child("Environment")
    if env is None:
        raise SNSError.at(
            loc_of(sim, f), "<Simulation> has no <Environment>", "an AnimatLab project (.aproj)"
        )
    proj.physics_step_s = scaled(env.child("PhysicsTimeStep"), f, SI, 0.0)
    if boolean(sim.child("SetSimEnd"), f, False):
        proj.end_time_s = scaled(sim.child("SimEndTime"), f, SI, None, sim, "SimEndTime")
    orgs = env.child("Organisms")
    for org in orgs.all("Organism") if orgs is not None else []:
        oname = org.text_of("Name") or "organism"
        ns = org.child("NervousSystem")
        if ns is None:
            continue
        mods = ns.child("NeuralModules")
        if_mod = None
        for m in mods.all("Node") if mods is not None else []:
            mod = _module(m, f, oname)
            proj.modules.append(mod)
            if mod.module_type == "IntegrateFireSimModule" and if_mod is None:
                if_mod = mod
        for sub in ns.all("Node"):
            if _cls(sub).endswith("Nodes.Subsystem"):
                _walk_subsystem(sub, f, (sub.text_of("Text") or "subsystem",), if_mod, proj)
    proj.others.extend(body_elements(env, f))
    stims = sim.child("Stimuli")
    for s in stims.all("Stimulus") if stims is not None else []:
        proj.stimuli.append(_stimulus(s, f))
    proj.known_ids = {n.text.strip().lower() for n in root.iter("ID") if n.text}
    return proj
