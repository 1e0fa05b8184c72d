"""Mapping the AnimatLab element model to the project's network language (one file per module).

AnimatLab's IntegrateFireSim neuron, with every quantity per unit of its Size (AnimatLab's
convention: leak conductance 1 per Size, chemical conductances as given, injected currents
divided by Size), becomes the project's non-spiking neuron in absolute terms:

* G_m = Size µS, C = TimeConst·Size nF, E_r = RestingPot, I_bias = TonicStimulus;
* a graded (non-spiking chemical) synapse onto a neuron of Size s has g_max = SynAmp·s, the
  absolute thresholds E_lo = ThreshV, E_hi = SaturateV, and E_syn = Equil;
* the bursting (persistent, calcium-named) current GMaxCa·M·H becomes the NaP channel with
  G_Na = GMaxCa·Size, E_Na = the module's CaEquilPot, K_m = 1, K_h = 0.5 (fixed in AnimatLab),
  S_m, E_m, S_h, E_h from CaActivation and CaDeactivation, tau_h_max = CaDeactivation's
  TimeConstant; the initial state m0 = h0 = 0, V0 = rest (or AnimatLab's "initialise at the bottom
  of the burst" values, V0 = rest + 7.408 mV, m0 = 0.0945, h0 = 0.0208).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from ...errors import Diagnostic, Loc, SNSError
from .coverage import Coverage
from .equation import EquationError, linear
from .model import Connection, NeuralModule, Neuron, Project, Stimulus
from .stimseries import express, series

#: K_h of AnimatLab's inactivation gate (z_H = 0.5·exp(−S_H·(V − V_H))), K_m = 1
K_H = 0.5
#: AnimatLab's "BurstInitAtBottom" start: V = rest + 7.408 mV, M = 0.0945, H = 0.0208
BOTTOM_V, BOTTOM_M, BOTTOM_H = 7.408, 0.0945, 0.0208

# The m gate: AnimatLab integrates M with the voltage-dependent τ_M = T·M∞·√z (z = exp(−S_M·(V −
# V_M))), the form of its τ_H: the language's tau_m_max (docs/language.md) with τ_m,max = T, K_m = 1.

#: a stimulus is mapped only after checking it at every step; runs longer than this are not checked
MAX_CHECKED_SLICES = 20_000_000


def fmt(x: float) -> str:
    """A number as short as it round-trips: 5, -60, 0.05, 1.061, 1e-08."""
    if math.isfinite(x) and x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x)).replace("e+", "e")


def q(x: float, unit: str) -> str:
    """A quantity string such as '-60 mV'."""
    return f"{fmt(x)} {unit}"


_BAD = re.compile(r"[^A-Za-z0-9_]+")


def sanitise(name: str, fallback: str = "n") -> str:
    """A valid network name (``^[A-Za-z_][A-Za-z0-9_]*$``) from an AnimatLab name:
    "Comm. Vel.  3" → "Comm_Vel_3", "1" → "n1"."""
    s = _BAD.sub("_", name.strip()).strip("_")
    s = re.sub(r"__+", "_", s)
    if not s:
        s = fallback
    if s[0].isdigit():
        s = fallback + s
    return s


class Namer:
    """Unique sanitised names within one namespace (a clash gets _2, _3 ...)."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def __call__(self, name: str, fallback: str = "n") -> str:
        base = sanitise(name, fallback)
        out, k = base, 2
        while out in self.used:
            out, k = f"{base}_{k}", k + 1
        self.used.add(out)
        return out


@dataclass
class ModuleOutput:
    """One network file: the module it came from, its YAML text and its data (for tests)."""

    module: NeuralModule
    text: str
    neuron_names: dict[str, str] = field(default_factory=dict)  # AnimatLab ID -> network name
    dt_ms: float = 0.0
    duration_ms: float | None = None


def time_slice_s(proj: Project) -> float:
    """The simulation's time slice (s): the smallest of the physics and neural-module steps."""
    steps = [m.time_step_s for m in proj.modules if 1e-10 <= m.time_step_s <= 1.0]
    if 1e-10 <= proj.physics_step_s <= 1.0:
        steps.append(proj.physics_step_s)
    if not steps:
        raise SNSError.at(Loc(proj.path), "the file gives no time step", "a neural module's <TimeStep>")
    return min(steps)


def module_ratio(mod: NeuralModule, slice_s: float) -> int:
    """Time slices per step of ``mod``: AnimatLab rounds TimeStep/slice to the nearest integer."""
    return max(1, int(mod.time_step_s / slice_s + 0.5))


def _bad(e: Any, what: str, found: float, expected: str) -> Diagnostic:
    return Diagnostic(e.loc, f"{e.kind} {e.label()}: {what} is {fmt(found)}", expected)


def check_values(mod: NeuralModule) -> list[Diagnostic]:
    """Values AnimatLab's simulator cannot run (it divides by them or rejects them)."""
    out = []
    if not 1e-10 <= mod.time_step_s <= 1.0:  # AnimatLab's own range check of TimeStep
        out.append(_bad(mod, "TimeStep (s)", mod.time_step_s, "a time step from 1e-10 s to 1 s"))
    for n in mod.neurons:
        if not n.size > 0:
            out.append(_bad(n, "Size", n.size, "a positive relative size"))
        if not n.time_const_ms > 0:
            out.append(_bad(n, "TimeConst (ms)", n.time_const_ms, "a positive membrane time constant"))
        if n.gmax_ca < 0:
            out.append(_bad(n, "GMaxCa (µS)", n.gmax_ca, "a non-negative conductance"))
        if n.gmax_ca > 0:
            for what, v in (
                ("the activation TimeConstant (ms)", n.m_tau_ms),
                ("the deactivation TimeConstant (ms)", n.h_tau_ms),
            ):
                if not v > 0:
                    out.append(_bad(n, what, v, "a positive time constant"))
    for t in mod.synapse_types.values():
        if t.syn_kind == "nonspiking" and t.amp_uS < 0:
            out.append(_bad(t, "SynAmp (µS)", t.amp_uS, "a non-negative conductance"))
    return out


def _neuron_spec(n: Neuron, mod: NeuralModule, cov: Coverage) -> dict[str, Any]:
    spec: dict[str, Any] = {
        "C": q(n.time_const_ms * n.size, "nF"),
        "G_m": q(n.size, "uS"),
        "E_r": q(n.resting_mV, "mV"),
    }
    if n.tonic_nA != 0.0:
        spec["I_bias"] = q(n.tonic_nA, "nA")
    if n.gmax_ca > 0.0:
        spec["nap"] = {
            "G_Na": q(n.gmax_ca * n.size, "uS"),
            "E_Na": q(mod.ca_equil_mV, "mV"),
            "S_m": q(n.m_slope, "/mV"),
            "E_m": q(n.m_mid_mV, "mV"),
            "K_m": 1,
            "S_h": q(n.h_slope, "/mV"),
            "E_h": q(n.h_mid_mV, "mV"),
            "K_h": K_H,
            "tau_h_max": q(n.h_tau_ms, "ms"),
            "tau_m_max": q(n.m_tau_ms, "ms"),
        }
        if n.init_at_bottom:
            spec["V0"] = q(n.resting_mV + BOTTOM_V, "mV")
            spec["m0"], spec["h0"] = BOTTOM_M, BOTTOM_H
        else:
            spec["m0"], spec["h0"] = 0, 0
    sub = f" in subsystem '{' / '.join(n.subsystem)}'" if n.subsystem else ""
    spec["doc"] = f"AnimatLab neuron '{n.name}' (ID {n.id}){sub}"
    if n.noise_mV != 0.0:
        cov.miss(
            n, f"Noise of {fmt(n.noise_mV)} mV (random potential fluctuation) not imported", "neuron feature"
        )
    if n.ion_channels:
        cov.miss(n, f"{n.ion_channels} Hodgkin-Huxley ion channel(s) not imported", "neuron feature")
    return spec


def _dangling(c: Connection, end: str, nid: str, mod: NeuralModule, proj: Project) -> SNSError:
    known = (
        "an element that is not a neuron of this module"
        if nid in proj.known_ids
        else "no element of the file"
    )
    return SNSError.at(
        c.at(end),
        f"synapse '{c.name}' (ID {c.id}): its {end} ID '{nid}' names {known}",
        f"the ID of a neuron of neural module '{mod.name}'",
    )


def _flow(value: Any) -> str:
    """One YAML flow value (a mapping, list or string) on one line."""
    import json

    import yaml

    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a YAML double-quoted scalar

    return yaml.safe_dump(
        value, default_flow_style=True, width=10**9, allow_unicode=True, sort_keys=False
    ).strip()


def map_module(proj: Project, mod: NeuralModule, cov: Coverage, end_ms: float | None) -> ModuleOutput:
    """The network file of one IntegrateFireSim module, recording what maps in ``cov``.

    Args:
        proj: the file the module belongs to (time steps, stimuli, charts).
        mod: the module.
        cov: the coverage report, updated in place.
        end_ms: the simulation's end (ms), written as ``simulation.duration``; None for none.

    Returns:
        The :class:`ModuleOutput` (YAML text in the project's units: mV, nA, µS, nF, ms).

    Raises:
        SNSError: values AnimatLab's simulator cannot run (:func:`check_values`), or IDs that
            do not resolve (a synapse's type, source or target), one diagnostic each.
    """
    bad = check_values(mod)
    if bad:
        raise SNSError(bad)
    slice_s = time_slice_s(proj)
    ratio = module_ratio(mod, slice_s)
    dt_ms = float(f"{slice_s * ratio * 1000.0:.12g}")  # 3 × 0.2 ms is 0.6 ms, not 0.6000000000000001
    errors: list[Diagnostic] = []
    names = Namer()
    nrn_name: dict[str, str] = {}
    enabled: dict[str, Neuron] = {}
    specs: list[tuple[tuple[str, ...], str, dict[str, Any]]] = []
    for n in mod.neurons:
        if not n.enabled:
            cov.miss(n, "disabled in AnimatLab (it and its synapses have no effect there)")
            continue
        name = names(n.name)
        nrn_name[n.id] = name
        enabled[n.id] = n
        specs.append((n.subsystem, name, _neuron_spec(n, mod, cov)))
        cov.ok("neuron")
    all_ids = {n.id for n in mod.neurons}

    # synapse types used by graded synapses; spiking and electrical synapses are listed
    type_names = Namer()
    syn_types: dict[str, str] = {}
    syn_type_specs: dict[str, dict[str, Any]] = {}
    merged: dict[tuple[str, str, str], dict[str, Any]] = {}
    order: list[tuple[str, str, str]] = []
    used_types: set[str] = set()
    for c in mod.connections:
        t = mod.synapse_types.get(c.type_id)
        if t is None:
            errors.append(
                Diagnostic(
                    c.at("type"),
                    f"synapse '{c.name}' (ID {c.id}): its synapse type ID '{c.type_id}' "
                    "names no synapse type of the module",
                    f"the ID of a synapse type of neural module '{mod.name}'",
                )
            )
            continue
        if c.name in ("", "connexion", "synapse"):
            c.name = t.name  # a .asim connexion has no name: call it by its type
        for end, nid in (("source", c.source_id), ("target", c.target_id)):
            if nid not in all_ids:
                errors.extend(_dangling(c, end, nid, mod, proj).diagnostics)
        if c.source_id not in all_ids or c.target_id not in all_ids:
            continue
        used_types.add(t.id)
        label_kind = {
            "spiking": "spiking chemical synapse (spikes are not modelled)",
            "electrical": "electrical synapse (gap junction)",
        }
        code_kind = (
            {0: "spiking", 1: "nonspiking", 2: "electrical"}.get(c.type_code, t.syn_kind)
            if c.type_code is not None
            else t.syn_kind
        )
        if t.syn_kind != "nonspiking" or code_kind != "nonspiking":
            kind = t.syn_kind if t.syn_kind != "nonspiking" else code_kind
            cov.miss(
                c,
                f"{label_kind.get(kind, kind)} of type '{t.name}' from "
                f"{_nlabel(mod, c.source_id)} to {_nlabel(mod, c.target_id)}",
                "synapse",
            )
            continue
        if c.source_id not in enabled or c.target_id not in enabled:
            cov.miss(c, "from or to a disabled neuron", "synapse")
            continue
        if not t.saturate_mV > t.thresh_mV:
            cov.miss(
                c,
                f"synapse type '{t.name}' saturates at {fmt(t.saturate_mV)} mV, not above its "
                f"threshold {fmt(t.thresh_mV)} mV (a step, which the graded synapse cannot express)",
                "synapse",
            )
            continue
        if t.id not in syn_types:
            syn_types[t.id] = type_names(t.name, "syn")
            syn_type_specs[syn_types[t.id]] = {
                "E_syn": q(t.equil_mV, "mV"),
                "E_lo": q(t.thresh_mV, "mV"),
                "E_hi": q(t.saturate_mV, "mV"),
                "g_max": q(t.amp_uS, "uS"),
                "doc": f"AnimatLab synapse type '{t.name}' (ID {t.id})",
            }
        key = (nrn_name[c.source_id], nrn_name[c.target_id], syn_types[t.id])
        g = t.amp_uS * enabled[c.target_id].size
        if key in merged:
            merged[key]["_g"] += g
            merged[key]["_n"] += 1
        else:
            merged[key] = {"_g": g, "_n": 1, "_default": t.amp_uS}
            order.append(key)
        cov.ok("synapse")
    if errors:
        raise SNSError(errors)
    synapses = []
    for key in order:
        m = merged[key]
        s: dict[str, Any] = {"from": key[0], "to": key[1], "type": key[2]}
        if m["_g"] != m["_default"]:
            s["g_max"] = q(m["_g"], "uS")
        synapses.append(s)
        if m["_n"] > 1:
            cov.notes.append(
                f"{m['_n']} AnimatLab synapses {key[0]} -> {key[1]} of type '{key[2]}' are one "
                f"statement with their summed conductance {q(m['_g'], 'uS')}"
            )
    cov.ok("synapse type", len(syn_types))
    unused = [t.name for tid, t in mod.synapse_types.items() if tid not in used_types]
    if unused:
        cov.notes.append(
            f"{len(unused)} synapse types of module '{mod.name}' are used by no synapse and are "
            f"not imported: " + ", ".join(f"'{u}'" for u in unused)
        )

    # stimuli on this module's neurons
    n_steps = None
    if end_ms is not None:
        n_steps = int(round(end_ms / dt_ms))
    inputs: dict[str, dict[str, Any]] = {}
    stimuli: list[dict[str, Any]] = []
    in_names = Namer()
    for st in proj.stimuli:
        if st.target_id not in all_ids:
            continue
        _map_stimulus(
            st, mod, enabled, nrn_name, slice_s, ratio, dt_ms, n_steps, in_names, inputs, stimuli, cov
        )

    # records: the charts' membrane-voltage columns of this module's neurons
    record: list[str] = []
    for col in proj.columns:
        if col.target_id not in all_ids:
            continue
        if col.data_type.lower() == "membranevoltage" and col.target_id in nrn_name:
            if nrn_name[col.target_id] not in record:
                record.append(nrn_name[col.target_id])
            cov.ok("chart column")
        else:
            cov.miss(
                col,
                f"records '{col.data_type}' of {_nlabel(mod, col.target_id)} (only membrane "
                "voltages are recorded)",
            )

    text = _emit(proj, mod, specs, syn_type_specs, synapses, inputs, stimuli, record, dt_ms, end_ms)
    return ModuleOutput(mod, text, nrn_name, dt_ms, end_ms)


def _nlabel(mod: NeuralModule, nid: str) -> str:
    for n in mod.neurons:
        if n.id == nid:
            return f"'{n.name}' (ID {n.id})"
    return f"ID {nid}"


def _map_stimulus(
    st: Stimulus,
    mod: NeuralModule,
    enabled: dict[str, Neuron],
    nrn_name: dict[str, str],
    slice_s: float,
    ratio: int,
    dt_ms: float,
    n_steps: int | None,
    in_names: Namer,
    inputs: dict[str, dict[str, Any]],
    stimuli: list[dict[str, Any]],
    cov: Coverage,
) -> None:
    if not st.enabled:
        cov.notes.append(
            f"stimulus {st.label()} is disabled in AnimatLab (no effect there) and is not imported"
        )
        return
    if st.stim_type != "Current":
        cov.miss(st, f"a '{st.stim_type}' stimulus (only current stimuli are imported)")
        return
    if st.target_id not in enabled:
        cov.miss(st, "on a disabled neuron")
        return
    if st.current_type not in ("Tonic", "Repetitive", "Burst"):
        cov.miss(st, f"current type '{st.current_type}' is none of Tonic, Repetitive, Burst")
        return
    if st.equation:
        try:
            lin = linear(st.equation, st.equation_form)
        except EquationError as exc:
            cov.miss(st, f"its equation '{st.equation}' cannot be read ({exc})")
            return
        if lin is None:
            cov.miss(st, f"its equation '{st.equation}' is not linear in t (only a ramp a·t + b is imported)")
            return
        if st.current_type != "Tonic":
            cov.miss(st, f"an equation on a {st.current_type} stimulus (evaluated only at cycle starts)")
            return
    steps = n_steps
    if steps is None:
        if st.always_active:
            cov.miss(st, "always active but the file sets no simulation end, so its time course is unbounded")
            return
        steps = int(round((st.end_s * 1000.0) / dt_ms)) + 2
    if steps * ratio > MAX_CHECKED_SLICES:
        cov.miss(
            st,
            f"the run has {steps * ratio:,} time slices, more than the {MAX_CHECKED_SLICES:,} "
            "over which a stimulus is checked step by step",
        )
        return
    v_slices = series(st, slice_s, steps * ratio)
    v = v_slices[ratio - 1 :: ratio][:steps]
    cands, reason = express(st, v, dt_ms)
    if cands is None:
        cov.miss(st, reason)
        return
    if not cands:
        cov.notes.append(f"stimulus {st.label()} injects no current during the run and is not imported")
        return
    name = in_names(st.name, "stim")
    inputs[name] = {
        "targets": [nrn_name[st.target_id]],
        "doc": f"AnimatLab {st.current_type} current stimulus '{st.name}' (ID {st.id})",
    }
    for c in cands:
        out: dict[str, Any] = {"input": name, "kind": c["kind"]}
        for key, unit in (
            ("value", "nA"),
            ("start", "ms"),
            ("stop", "ms"),
            ("width", "ms"),
            ("period", "ms"),
            ("offset", "nA"),
            ("slope", "nA/ms"),
        ):
            if key in c and not (key == "stop" and math.isinf(c[key])):
                out[key] = q(c[key], unit)
        stimuli.append(out)
    cov.ok("stimulus")


def _emit(
    proj: Project,
    mod: NeuralModule,
    specs: list[tuple[tuple[str, ...], str, dict[str, Any]]],
    syn_types: dict[str, dict[str, Any]],
    synapses: list[dict[str, Any]],
    inputs: dict[str, dict[str, Any]],
    stimuli: list[dict[str, Any]],
    record: list[str],
    dt_ms: float,
    end_ms: float | None,
) -> str:
    from pathlib import Path

    src = Path(proj.path).name
    lines = [
        f"# Imported from the AnimatLab file {src} by 'sns import animatlab'.",
        "# AnimatLab's names and IDs are kept in each element's doc; see docs/animatlab.md.",
        "version: 1",
        "doc: "
        + _flow(
            f"AnimatLab neural module '{mod.name}' (ID {mod.id}) of organism '{mod.organism}' from {src}"
        ),
    ]
    lines.append("neurons:" if specs else "neurons: {}")
    by_sub: dict[tuple[str, ...], list[tuple[str, dict[str, Any]]]] = {}
    for sub, name, spec in specs:
        by_sub.setdefault(sub, []).append((name, spec))
    for sub, items in by_sub.items():
        if sub:
            lines.append(f"  # subsystem: {' / '.join(sub)}")
        for name, spec in items:
            lines.append(f"  {name}: {_flow(spec)}")
    if syn_types:
        lines.append("synapse_types:")
        for name, spec in syn_types.items():
            lines.append(f"  {name}: {_flow(spec)}")
    if synapses:
        lines.append("synapses:")
        for s in synapses:
            lines.append(f"  - {_flow(s)}")
    if inputs:
        lines.append("inputs:")
        for name, spec in inputs.items():
            lines.append(f"  {name}: {_flow(spec)}")
        lines.append("stimuli:")
        for s in stimuli:
            lines.append(f"  - {_flow(s)}")
    if record:
        lines.append(f"record: {_flow(record)}")
    simulation: dict[str, Any] = {"dt": q(dt_ms, "ms")}
    if end_ms is not None:
        simulation["duration"] = q(end_ms, "ms")
    lines.append(f"simulation: {_flow(simulation)}")
    return "\n".join(lines) + "\n"


def project_end_ms(proj: Project) -> float | None:
    """The simulation's end (ms) when the file sets one."""
    # AnimatLab stops only at an end time > 0
    return proj.end_time_s * 1000.0 if proj.end_time_s is not None and proj.end_time_s > 0 else None


def map_project(proj: Project) -> tuple[list[ModuleOutput], Coverage]:
    """Map every IntegrateFireSim module of a file to a network file.

    A module with AnimatLab's HH or Cd flag set is not imported (listed in the report, with
    why), and so are other kinds of module and the body.

    Args:
        proj: the parsed file.

    Returns:
        (one :class:`ModuleOutput` per imported module, the coverage report of the whole file).

    Raises:
        SNSError: as :func:`map_module`, or a stimulus or chart column whose target ID names no
            element of the file.
    """
    cov = Coverage(proj.path)
    outs: list[ModuleOutput] = []
    end_ms = project_end_ms(proj)
    for mod in proj.modules:
        if mod.module_type == "IntegrateFireSimModule":
            bad = [k for k in ("HH", "Cd") if mod.flags.get(k)]
            if bad:
                cov.miss(
                    mod,
                    f"{' and '.join(bad)} set: "
                    + ("HH integrates without the leak; " if "HH" in bad else "")
                    + ("Cd blocks every chemical synapse and the bursting current" if "Cd" in bad else ""),
                )
                continue
            outs.append(map_module(proj, mod, cov, end_ms))
            cov.ok("neural module")
        elif mod.module_type == "PhysicsNeuralModule":
            cov.miss(mod, "the link between the body and the nervous system (its adapters are listed below)")
        else:
            cov.miss(mod, f"a '{mod.module_type}' module (only IntegrateFireSim modules are imported)")
    module_ids = {n.id for m in proj.modules for n in m.neurons}
    for st in proj.stimuli:
        if st.target_id in module_ids:
            continue
        if st.target_id not in proj.known_ids:
            raise SNSError.at(
                st.at("target"),
                f"stimulus {st.label()}: its target ID '{st.target_id}' names no element of the file",
                "the ID of a neuron or body part",
            )
        cov.miss(st, f"on a target that is not a neuron of an imported module (ID {st.target_id})")
    for col in proj.columns:
        if col.target_id in module_ids:
            continue
        if col.target_id not in proj.known_ids:
            raise SNSError.at(
                col.at("target"),
                f"chart column {col.label()}: its target ID '{col.target_id}' names no element of the file",
                "the ID of a neuron or body part",
            )
        cov.miss(col, f"records '{col.data_type}' of a body part or another module's element")
    for e in proj.others:
        cov.miss(e, _other_reason(e.kind), e.kind)
    if not proj.charts_in_file:
        cov.notes.append(
            "a GUI project keeps its charts in separate tool files, so no 'record' list is "
            "written (sns run records every neuron)"
        )
    if not any(m.module_type == "IntegrateFireSimModule" for m in proj.modules):
        cov.notes.append("the file has no IntegrateFireSim neural module: no network file is written")
    if end_ms is None:
        cov.notes.append("the file sets no simulation end: no duration is written (give sns run --duration)")
    return outs, cov


def _other_reason(kind: str) -> str:
    if kind.startswith("adapter"):  # adapter nodes (.asim, .aproj) and their links (.aproj)
        return "body-to-neuron or neuron-to-body link (polynomial gain) not imported; use a body mapping"
    if kind in ("body", "joint", "muscle", "stretch receptor"):
        return "physical body part; bodies are described by the project's body files, not imported"
    if kind.startswith("body node"):
        return "a body part placed in the diagram for its adapters; bodies are not imported"
    if kind == "external synapse":
        return "a synapse between neural modules"
    return "not part of the IntegrateFireSim network"
