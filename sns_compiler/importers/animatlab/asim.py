"""Reading an AnimatLab standalone simulation (``.asim``) into the element model.

An ``.asim`` is what the AnimatLab GUI hands to its simulator: plain numbers in the simulator's
units (mV, ms, µS, nA for neurons and synapses; s and A for stimuli and the simulation).
"""

from __future__ import annotations

from ...errors import SNSError
from .model import ChartColumn, Connection, Element, NeuralModule, Neuron, Project, Stimulus, SynapseType
from .values import boolean, field_locs, integer, loc_of, plain
from .xmlread import XNode

_SYN_KINDS = {"nonspikingchemical": "nonspiking", "spikingchemical": "spiking", "electrical": "electrical"}


def _name(node: XNode, default: str = "") -> str:
    return node.text_of("Name") or node.text_of("ColumnName") or default


def _id(node: XNode) -> str:
    return (node.text_of("ID") or "").strip().lower()


def read_neuron(n: XNode, f: str) -> Neuron:
    """One <Neuron> of an IntegrateFireSim module."""

    def num(tag: str, default: float | None = None) -> float:
        return plain(n.child(tag), f, default, n, tag)

    act, deact = n.child("CaActivation"), n.child("CaDeactivation")
    channels = n.child("IonChannels")
    neuron = Neuron(
        "neuron",
        _name(n),
        _id(n),
        loc_of(n, f),
        enabled=boolean(n.child("Enabled"), f, True),
        tonic_nA=num("TonicStimulus", 0.0),
        noise_mV=num("Noise", 0.0),
        resting_mV=num("RestingPot"),
        size=num("Size"),
        time_const_ms=num("TimeConst"),
        initial_thresh_mV=num("InitialThresh", 0.0),
        gmax_ca=num("GMaxCa", 0.0),
        init_at_bottom=boolean(n.child("BurstInitAtBottom"), f, True),
        ion_channels=len(channels.children) if channels is not None else 0,
    )
    if act is not None:
        neuron.m_mid_mV = plain(act.child("MidPoint"), f, None, act, "MidPoint")
        neuron.m_slope = plain(act.child("Slope"), f, None, act, "Slope")
        neuron.m_tau_ms = plain(act.child("TimeConstant"), f, None, act, "TimeConstant")
    if deact is not None:
        neuron.h_mid_mV = plain(deact.child("MidPoint"), f, None, deact, "MidPoint")
        neuron.h_slope = plain(deact.child("Slope"), f, None, deact, "Slope")
        neuron.h_tau_ms = plain(deact.child("TimeConstant"), f, None, deact, "TimeConstant")
    return neuron


def read_module(m: XNode, f: str, organism: str) -> NeuralModule:
    """One <NeuralModule>; only IntegrateFireSimModule contents are read in detail."""
    mtype = m.text_of("Type") or ""
    mod = NeuralModule(
        "neural module",
        m.text_of("ModuleName") or mtype,
        _id(m),
        loc_of(m, f),
        module_type=mtype,
        organism=organism,
        time_step_s=plain(m.child("TimeStep"), f, 0.0),
    )
    if mtype != "IntegrateFireSimModule":
        return mod
    mod.ca_equil_mV = plain(m.child("CaEquilPot"), f, 200.0)
    mod.flags = {k: boolean(m.child(k), f, False) for k in ("TTX", "Cd", "HH")}
    syn = m.child("Synapses")
    for group in syn.children if syn is not None else []:
        for st in group.all("SynapseType"):
            kind = _SYN_KINDS.get((st.text_of("Type") or "").lower(), (st.text_of("Type") or "?").lower())
            t = SynapseType("synapse type", _name(st), _id(st), loc_of(st, f), syn_kind=kind)
            if kind == "nonspiking":
                t.equil_mV = plain(st.child("Equil"), f, None, st, "Equil")
                t.amp_uS = plain(st.child("SynAmp"), f, None, st, "SynAmp")
                t.thresh_mV = plain(st.child("ThreshV"), f, None, st, "ThreshV")
                t.saturate_mV = plain(st.child("SaturateV"), f, None, st, "SaturateV")
            mod.synapse_types[t.id] = t
    neurons = m.child("Neurons")
    for n in neurons.all("Neuron") if neurons is not None else []:
        mod.neurons.append(read_neuron(n, f))
    cxs = m.child("Connexions")
    for c in cxs.all("Connexion") if cxs is not None else []:
        mod.connections.append(
            Connection(
                "synapse",
                _name(c, "connexion"),
                _id(c),
                loc_of(c, f),
                source_id=(c.text_of("SourceID") or "").lower(),
                target_id=(c.text_of("TargetID") or "").lower(),
                type_id=(c.text_of("SynapseTypeID") or "").lower(),
                type_code=integer(c.child("Type"), f, None),
                delay_ms=plain(c.child("Delay"), f, 0.0),
                field_locs=field_locs(c, f, source="SourceID", target="TargetID", type="SynapseTypeID"),
            )
        )
    return mod


def read_stimulus(s: XNode, f: str) -> Stimulus:
    """One <Stimulus> of <ExternalStimuli>."""

    def num(tag: str, default: float = 0.0) -> float:
        return plain(s.child(tag), f, default)

    eq = s.text_of("CurrentOnEquation")
    return Stimulus(
        "stimulus",
        _name(s),
        _id(s),
        loc_of(s, f),
        stim_type=s.text_of("Type") or "",
        current_type=s.text_of("CurrentType") or "Tonic",
        enabled=boolean(s.child("Enabled"), f, True),
        always_active=boolean(s.child("AlwaysActive"), f, False),
        target_id=(s.text_of("TargetNodeID") or s.text_of("TargetID") or "").lower(),
        start_s=num("StartTime"),
        end_s=num("EndTime"),
        cycle_on_s=num("CycleOnDuration"),
        cycle_off_s=num("CycleOffDuration"),
        burst_on_s=num("BurstOnDuration"),
        burst_off_s=num("BurstOffDuration"),
        current_on_A=num("CurrentOn", 10e-9),
        current_off_A=num("CurrentOff"),
        current_burst_off_A=num("CurrentBurstOff"),
        equation=eq if eq else None,
        equation_form="postfix",
        field_locs=field_locs(s, f, target="TargetNodeID"),
    )


def body_elements(root: XNode, f: str) -> list[Element]:
    """Rigid bodies (boxes, planes, muscles, receptors, attachments ...) and joints, anywhere."""
    out: list[Element] = []
    for node in root.iter():
        if node.tag in ("RigidBody", "Joint"):
            kind = "joint" if node.tag == "Joint" else "body"
            btype = node.text_of("Type") or node.text_of("PartType") or "?"
            if "muscle" in btype.lower():
                kind = "muscle"
            elif "receptor" in btype.lower():
                kind = "stretch receptor"
            out.append(Element(kind, f"{_name(node)} [{btype}]", _id(node), loc_of(node, f)))
    return out


def read_asim(root: XNode, f: str) -> Project:
    """Read a parsed standalone simulation (``.asim``) into the element model.

    Numbers are taken as they are: an ``.asim`` already holds them in the simulator's units.

    Args:
        root: the ``<Simulation>`` element.
        f: the file name, for positions in messages.

    Returns:
        The :class:`Project`.

    Raises:
        SNSError: at its position, for a missing ``<Environment>``, or a malformed or missing
            value.
    """
    proj = Project(f, "asim")
    env = root.child("Environment")
    if env is None:
        raise SNSError.at(
            loc_of(root, f), "<Simulation> has no <Environment>", "an AnimatLab standalone simulation (.asim)"
        )
    proj.physics_step_s = plain(env.child("PhysicsTimeStep"), f, 0.0)
    if boolean(root.child("SetSimEnd"), f, False):
        proj.end_time_s = plain(root.child("SimEndTime"), f, None, root, "SimEndTime")
    for org in root.iter("Organism"):
        oname = org.text_of("Name") or "organism"
        ns = org.child("NervousSystem")
        mods = ns.child("NeuralModules") if ns is not None else None
        for m in mods.all("NeuralModule") if mods is not None else []:
            mod = read_module(m, f, oname)
            proj.modules.append(mod)
            if mod.module_type == "PhysicsNeuralModule":
                ads = m.child("Adapters")
                for a in ads.all("Adapter") if ads is not None else []:
                    proj.others.append(
                        Element(f"adapter ({a.text_of('Type') or '?'})", _name(a), _id(a), loc_of(a, f))
                    )
        ext = ns.child("ExternalSynapses") if ns is not None else None
        for m in mods.all("NeuralModule") if mods is not None else []:
            ext = m.child("ExternalSynapses")
            for e in ext.children if ext is not None else []:
                proj.others.append(Element("external synapse", _name(e), _id(e), loc_of(e, f)))
    proj.others.extend(body_elements(env, f))
    stims = root.child("ExternalStimuli")
    for s in stims.all("Stimulus") if stims is not None else []:
        proj.stimuli.append(read_stimulus(s, f))
    charts = root.child("DataCharts")
    for ch in charts.all("DataChart") if charts is not None else []:
        cname = _name(ch)
        cols = ch.child("DataColumns")
        for c in cols.all("DataColumn") if cols is not None else []:
            proj.columns.append(
                ChartColumn(
                    "chart column",
                    _name(c),
                    _id(c),
                    loc_of(c, f),
                    chart=cname,
                    data_type=c.text_of("DataType") or "",
                    target_id=(c.text_of("TargetID") or "").lower(),
                    field_locs=field_locs(c, f, target="TargetID"),
                )
            )
    proj.known_ids = {n.text.strip().lower() for n in root.iter("ID") if n.text}
    return proj
