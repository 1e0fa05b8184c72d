"""A test harness for subnetworks: load a template (or any network), drive ports, assert on outputs.

Public API, usable from any pytest suite (see ``docs/testing.md``):

```python
from sns_compiler.testing import Harness

h = Harness.template("networks/lib/transmission.yaml", "transmission", params={"k": 1})
res = h.run("300 ms", drive={"in": ("step", "20 nA", "50 ms")})
res.assert_steady("out", "20 mV", tol="0.5 mV")          # relative to the neuron's rest
```

:meth:`Harness.template` wraps one template in a generated network (an instance ``dut`` of it,
one input channel per ``in``/``inout`` port, named like the port); :meth:`Harness.network` takes
any network file (its input channels are the drivable names). Names in :meth:`Result` methods
may be a port of the wrapped template (``"out"``), a neuron local to it (``"pp"``, ``"int.u1"``)
or a full hierarchical name (``"dut.pp"``).

Stimuli (``drive``) are tuples ``(kind, *args)``, dicts in the network-file form, or lists of
those. Plain numbers are nA and ms; strings carry units (``"20 nA"``, ``"50 ms"``):

```text
("constant", value)            ("step", value, start[, stop])
("pulse", value, start, width) ("ramp", slope_per_ms, start[, stop])
("sine", amplitude, period[, offset])
{"kind": "pulse", "value": "10 nA", "start": "1 s", "width": "5 ms", "period": "2 s"}
```

A *plant* closes the loop: a callable ``plant(loop)`` called before every neural step with a
:class:`Loop` through which it reads voltages (``loop.U(name)``), injects currents for the step
(``loop.inject(name, nA)``) and logs its own variables (``loop.log("theta", x)``, read back with
``Result.trace("theta")``).

Every ``assert_*`` method raises :class:`HarnessAssertionError` (an ``AssertionError``) with the
measured and expected values, and returns the measured value. Tolerances are quantities
(``"0.5 mV"``, ``"2 ms"``) or relative (``"5 %"``, of the expected value). Units: mV, nA, ms.
"""

from __future__ import annotations

import glob
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .compiler import CompiledNetwork, compile_graph
from .elaborate import elaborate, elaborate_source
from .gates import h_inf
from .graph import NetworkGraph
from .simulator import Simulator
from .stimuli import KEY_DIMS, channel_currents
from .units import parse_quantity

__all__ = [
    "FirstOrderJoint",
    "Harness",
    "HarnessAssertionError",
    "Loop",
    "Result",
    "ParamInfo",
    "crossings",
    "template_params",
    "wrapper_model",
    "wrapper_yaml",
    "quantity",
]

DUT = "dut"


class HarnessAssertionError(AssertionError):
    """A harness assertion failed; ``measured`` and ``expected`` hold the numbers."""

    def __init__(self, message: str, measured: Any = None, expected: Any = None) -> None:
        super().__init__(message)
        self.measured = measured
        self.expected = expected


def quantity(x: Any, dim: str) -> float:
    """A number (already canonical: mV, nA, ms, ...) or a string with a unit → canonical float."""
    if isinstance(x, bool):
        raise TypeError(f"expected a {dim}, found {x!r}")
    if isinstance(x, (int, float, np.floating, np.integer)):
        return float(x)
    return float(parse_quantity(str(x), dim).value)


def _tol(tol: Any, expected: float, dim: str) -> float:
    """Absolute tolerance from '0.5 mV', 0.5 or '5 %' (of |expected|)."""
    if isinstance(tol, str) and tol.strip().endswith("%"):
        return abs(expected) * float(tol.strip()[:-1]) / 100.0
    return abs(quantity(tol, dim))


_STIM_ARGS = {
    "constant": ("value",),
    "step": ("value", "start", "stop"),
    "pulse": ("value", "start", "width"),
    "ramp": ("slope", "start", "stop"),
    "sine": ("amplitude", "period", "offset"),
}
#: the harness gives stimulus amounts as currents; times and rates as in network files
_STIM_DIMS = {
    **KEY_DIMS,
    "value": "current",
    "amplitude": "current",
    "offset": "current",
    "slope": "current_rate",
}


def _stimulus(channel: str, spec: Any) -> dict[str, Any]:
    if isinstance(spec, Mapping):
        items = dict(spec)
        kind = items.pop("kind")
    else:
        kind, *args = spec
        names = _STIM_ARGS.get(kind)
        if names is None:
            raise ValueError(f"stimulus kind {kind!r}: use one of {', '.join(_STIM_ARGS)} (or a dict)")
        if len(args) > len(names):
            raise ValueError(f"a {kind} stimulus takes ({', '.join(names)}), found {len(args)} values")
        items = dict(zip(names, args, strict=False))
    st: dict[str, Any] = {"input": channel, "kind": kind}
    for k, v in items.items():
        if k in ("file", "column"):
            st[k] = v
        elif k == "slope" and isinstance(v, str):
            st[k] = quantity(v, "current_rate")
        else:
            st[k] = quantity(v, _STIM_DIMS.get(k, "dimensionless"))
    return st


def _stimuli(drive: Mapping[str, Any] | None, channels: list[str]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for name, spec in (drive or {}).items():
        if name not in channels:
            raise KeyError(f"no drivable port or input '{name}'; have: {', '.join(channels) or '(none)'}")
        specs = spec if isinstance(spec, list) else [spec]
        out.extend(_stimulus(name, s) for s in specs)
    return out


@dataclass
class ParamInfo:
    """A template parameter as declared: name, default text, canonical unit, bounds, doc."""

    name: str
    default: str | None
    unit: str
    dim: str
    min: str | None = None
    max: str | None = None
    doc: str = ""


def template_params(library: str | Path, name: str) -> list[ParamInfo]:
    """The declared parameters of template ``name`` in ``library`` (its own file's templates)."""
    from .loader import Loader
    from .models import ParamSpec
    from .units import DIMENSIONS, canonical_unit, dim_name

    src = Loader().load(library)
    tpl = src.model.templates.get(name)
    if tpl is None:
        raise KeyError(f"no template '{name}' in {library}; have: {', '.join(src.model.templates)}")
    out = []
    for pname, spec in tpl.params.items():
        if not isinstance(spec, ParamSpec):
            spec = ParamSpec(default=spec)
        default = None if spec.default is None else str(spec.default)
        dim = DIMENSIONS["dimensionless"]
        if spec.dim:
            dim = DIMENSIONS[spec.dim]
        elif default is not None:
            try:
                dim = parse_quantity(default).dim
            except ValueError:
                pass
        unit = canonical_unit(dim) if dim != DIMENSIONS["dimensionless"] else ""
        out.append(
            ParamInfo(
                pname,
                default,
                "" if unit == "1" else unit,
                dim_name(dim),
                None if spec.min is None else str(spec.min),
                None if spec.max is None else str(spec.max),
                spec.doc or "",
            )
        )
    return out


def wrapper_model(library: str | Path, name: str, params: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The network (as plain data of a network file) that instantiates template ``name`` of
    ``library`` as ``dut`` with one input channel (scale 1 nA) per in/inout port, named like the
    port. Numeric ``params`` are taken in the canonical unit of the parameter's default."""
    from .loader import Loader

    lib = Path(library).resolve()
    if not lib.is_file():
        raise FileNotFoundError(f"library file not found: {library}")
    infos = template_params(lib, name)
    units = {p.name: p.unit for p in infos}
    inst_params = {
        k: (v if isinstance(v, str) else f"{float(v)!r} {units.get(k, '')}".strip())
        for k, v in (params or {}).items()
    }
    base: dict[str, Any] = {
        "version": 1,
        "imports": {"lib": str(lib)},
        "instances": {DUT: {"template": f"lib.{name}", "params": inst_params}},
    }
    tpl = Loader().load(lib).model.templates[name]
    inputs = {}
    for pname, spec in tpl.ports.items():
        d = "inout" if isinstance(spec, str) else spec.dir
        if d in ("in", "inout"):
            inputs[pname] = {"targets": [f"{DUT}.{pname}"], "scale": "1 nA"}
    if inputs:
        base["inputs"] = inputs
    return base


def wrapper_yaml(library: str | Path, name: str, params: Mapping[str, Any] | None = None) -> str:
    """:func:`wrapper_model` as the text of a network file (feed it to ``sns graph`` or ``sns run``)."""
    import yaml

    data = wrapper_model(library, name, params)
    return "# generated by sns_compiler.testing.wrapper_yaml\n" + yaml.safe_dump(data, sort_keys=False)


def crossings(t: np.ndarray, x: np.ndarray, level: float, direction: str = "up") -> np.ndarray:
    """Times (linearly interpolated) at which ``x`` crosses ``level`` upwards/downwards/both."""
    x = np.asarray(x, dtype=float)
    a, b = x[:-1] - level, x[1:] - level
    if direction == "up":
        idx = np.nonzero((a < 0) & (b >= 0))[0]
    elif direction == "down":
        idx = np.nonzero((a > 0) & (b <= 0))[0]
    else:
        idx = np.nonzero(((a < 0) & (b >= 0)) | ((a > 0) & (b <= 0)))[0]
    frac = a[idx] / (a[idx] - b[idx])
    return t[idx] + frac * (t[idx + 1] - t[idx])


class Loop:
    """What a plant callback sees each step: time, voltages, current injection and a log."""

    def __init__(self, harness: Harness, sim: Simulator) -> None:
        self._h = harness
        self._sim = sim
        self.dt = sim.dt
        self.t = 0.0
        self.I = np.zeros(sim.net.n_neurons)
        self._logs: dict[str, list[float]] = {}
        self._idx: dict[str, int] = {}

    def _i(self, name: str) -> int:
        i = self._idx.get(name)
        if i is None:
            i = self._idx[name] = self._h.index(name)
        return i

    def V(self, name: str) -> float:
        """Membrane potential (mV, absolute) of a port or neuron."""
        return float(self._sim.V[self._i(name)])

    def U(self, name: str) -> float:
        """Membrane potential relative to rest (mV)."""
        i = self._i(name)
        return float(self._sim.V[i] - self._sim.net.E_r[i])

    def inject(self, name: str, current: float) -> None:
        """Set the plant's current (nA) into a port or neuron for this step (added to the drive)."""
        self.I[self._i(name)] = current

    def log(self, key: str, value: float) -> None:
        """Record a plant variable for this step (read with ``Result.trace(key)``)."""
        self._logs.setdefault(key, []).append(float(value))


@dataclass
class FirstOrderJoint:
    """A first-order joint for closed-loop tests of a position controller (a plant callback).

    ``θ' = (u − θ)/τ`` with ``u = θ_rest + gain·(U_pos − U_neg)/R``: the two motor neurons pull the
    joint up and down against a spring towards ``θ_rest``; the joint is fed back as the current
    ``A·θ`` into ``pp`` (the ``B`` of I = A·θ + B is the PP neuron's tonic current in
    ``pi_controller``; give ``B`` here if the network has none). Angles in rad, τ in ms.
    ``theta`` is logged each step.
    """

    A: float
    B: float = 0.0
    theta_rest: float = 1.5
    gain: float = 2.0
    tau: float = 50.0
    theta0: float | None = None
    R: float = 20.0
    pos: str = "mn_pos"
    neg: str = "mn_neg"
    pp: str = "pp"
    theta: float = field(default=math.nan, init=False)

    def __post_init__(self) -> None:
        self.theta = self.theta_rest if self.theta0 is None else self.theta0

    def __call__(self, loop: Loop) -> None:
        if loop.t == 0.0:
            self.theta = self.theta_rest if self.theta0 is None else self.theta0
        loop.inject(self.pp, self.A * self.theta + self.B)
        loop.log("theta", self.theta)
        u = self.theta_rest + self.gain * (loop.U(self.pos) - loop.U(self.neg)) / self.R
        self.theta += loop.dt * (u - self.theta) / self.tau


@dataclass
class Harness:
    """A compiled network ready to be driven and measured. Build with :meth:`template` or :meth:`network`.

    Attributes:
        graph: the elaborated network.
        net: its compiled arrays.
        dt: time step [ms] of every run.
        prefix: ``"dut."`` for a wrapped template (local names are looked up under it), else ``""``.
        ports: port name → (direction, neuron names) of the wrapped template.
        source: what was loaded (``file:template`` or the network file), for messages.
    """

    graph: NetworkGraph
    net: CompiledNetwork
    dt: float = 0.1
    prefix: str = ""
    ports: dict[str, tuple[str, list[str]]] = field(default_factory=dict)  # port -> (dir, neuron names)
    source: str = ""
    _names: set[str] | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def template(
        cls,
        library: str | Path,
        name: str,
        params: Mapping[str, Any] | None = None,
        dt: float | str = 0.1,
    ) -> Harness:
        """Wrap template ``name`` of file ``library`` as instance ``dut`` with one input per in-port.

        The wrapping network is built in memory (no temporary file): errors name the harness
        and the template.

        Args:
            library: the network file that defines the template.
            name: the template's name in that file.
            params: template parameters; numbers (canonical units) or strings with units or
                expressions.
            dt: time step, ms or a string with a unit.

        Raises:
            SNSError: the file, template or a parameter is wrong (as compiling would report).
        """
        from .loader import Loader

        lib = Path(library).resolve()
        data = wrapper_model(library, name, params)
        loader = Loader()
        # in memory, no temporary file: errors name the harness and the template it wraps
        src = loader.add_source(data, None, f"<harness {lib.name}:{name}>", base=lib.parent)
        g = elaborate_source(loader, src)
        net = compile_graph(g)
        info = g.instances[DUT]
        ports = {p: (d, [g.names[i] for i in idx]) for p, (d, idx) in info.ports.items()}
        return cls(g, net, quantity(dt, "time"), DUT + ".", ports, f"{lib}:{name}")

    @classmethod
    def network(
        cls, path: str | Path, params: Mapping[str, Any] | None = None, dt: float | str | None = None
    ) -> Harness:
        """A whole network file; its input channels are the drivable names.

        Args:
            path: the network file.
            params: parameter overrides (``NAME`` or ``inst.path.NAME``); numbers are written
                as plain values, strings are expressions with units.
            dt: time step, ms or a string with a unit (default the file's ``simulation.dt``,
                else 0.1 ms).

        Raises:
            SNSError: any problem in the file or its imports.
        """
        p = {k: (v if isinstance(v, str) else repr(float(v))) for k, v in (params or {}).items()}
        g = elaborate(path, p)
        net = compile_graph(g)
        step = quantity(dt, "time") if dt is not None else float(net.dt or 0.1)
        return cls(g, net, step, "", {}, str(path))

    # ------------------------------------------------------------------ names
    def resolve(self, name: str) -> list[str]:
        """Neuron names a port, local name or full name stands for."""
        if name in self.ports:
            return list(self.ports[name][1])
        names = self.net.names
        if self._names is None:
            self._names = set(names)
        for cand in (self.prefix + name, name):
            if cand in self._names:
                return [cand]
        # a group name
        grp = [n for n in names if n.startswith(self.prefix + name + "[")]
        if grp:
            return grp
        self.net.neuron_index(self.prefix + name)  # raises with a suggestion
        return []

    def index(self, name: str) -> int:
        """Index of the single neuron a port or name stands for."""
        ns = self.resolve(name)
        if len(ns) != 1:
            raise KeyError(f"'{name}' stands for {len(ns)} neurons; name one of them")
        return self.net.neuron_index(ns[0])

    @property
    def inputs(self) -> list[str]:
        """Drivable input channels (port names for a template)."""
        return list(self.net.input_names)

    def count_neurons(self, type_name: str | None = None) -> int:
        """Number of neurons, or of neurons of a type (matched on the type's own name)."""
        if type_name is None:
            return len(self.graph.names)
        return sum(1 for t in self.graph.neuron_type if t == type_name or t.rsplit(".", 1)[-1] == type_name)

    def synapse_counts(self) -> dict[str, int]:
        """Synapse counts by synapse-type name (the last component of the scoped name)."""
        out: dict[str, int] = {}
        for k in self.graph.syn_type:
            n = self.graph.syn_type_names[int(k)].rsplit(".", 1)[-1]
            out[n] = out.get(n, 0) + 1
        return out

    def synapses_between(self, pre: str, post: str) -> list[dict[str, float]]:
        """Synapses from ``pre`` to ``post`` (ports or names): g_max, E_syn, E_lo, E_hi, type."""
        a, b = self.index(pre), self.index(post)
        g = self.graph
        out = []
        for k in np.nonzero((g.pre == a) & (g.post == b))[0]:
            d = {f: float(g.syn[f][k]) for f in g.syn}
            d["dE"] = d["E_syn"] - float(g.neurons["E_r"][b])
            d["type"] = g.syn_type_names[int(g.syn_type[k])].rsplit(".", 1)[-1]  # type: ignore[assignment]
            out.append(d)
        return out

    def assert_connected(self) -> None:
        """Every neuron is reachable from an in/inout port (or is tonic) and reaches an out/inout port."""
        import networkx as nx

        G = nx.DiGraph()
        G.add_nodes_from(range(len(self.graph.names)))
        G.add_edges_from(zip(self.graph.pre.tolist(), self.graph.post.tolist(), strict=True))
        idx = self.net.neuron_index
        ins = {idx(n) for d, ns in self.ports.values() if d in ("in", "inout") for n in ns}
        outs = {idx(n) for d, ns in self.ports.values() if d in ("out", "inout") for n in ns}
        if not self.ports:
            ins = {int(i) for ch in self.graph.inputs.values() for i in ch.targets}
            outs = set(G.nodes)
        ins |= {int(i) for i in np.nonzero(self.graph.neurons["I_bias"] != 0)[0]}  # tonic sources
        fwd: set[int] = set(ins)
        for i in ins:
            fwd |= nx.descendants(G, i)
        back: set[int] = set(outs)
        for i in outs:
            back |= nx.ancestors(G, i)
        bad_in = [self.graph.names[i] for i in G.nodes if i not in fwd]
        bad_out = [self.graph.names[i] for i in G.nodes if i not in back]
        if bad_in or bad_out:
            raise HarnessAssertionError(
                f"unreachable from any input: {bad_in or '-'}; reaching no output: {bad_out or '-'}",
                (bad_in, bad_out),
                ([], []),
            )

    # ------------------------------------------------------------------ running
    def run(
        self,
        duration: float | str,
        drive: Mapping[str, Any] | None = None,
        plant: Callable[[Loop], None] | None = None,
        record: list[str] | None = None,
        record_every: int = 1,
        V0: Mapping[str, float] | None = None,
    ) -> Result:
        """Simulate from rest (or ``V0``) and return a :class:`Result`.

        Args:
            duration: run length, ms or a string with a unit.
            drive: input (port or channel) name → stimulus: a tuple ``(kind, *args)``, a dict
                in the network-file form, or a list of those (see the module docstring).
            plant: called before every neural step with a :class:`Loop` (closes a loop; runs
                step by step in Python, so slower).
            record: ports or names to record (default every neuron).
            record_every: keep one sample every this many steps.
            V0: name → initial potential [mV] relative to rest; the NaP h gates of the network
                start at h∞ of those potentials.

        Returns:
            The recorded traces (times in ms, potentials in mV) and the plant's logs.

        Raises:
            KeyError: a ``drive`` name that is no input, or a ``V0`` name that stands for more
                than one neuron.
            ValueError: an unknown stimulus kind, or too many values for its kind.
            SNSError: a ``record`` or ``V0`` name that matches no neuron (with a suggestion).
            UnitError: a value whose unit has the wrong dimension.
        """
        T = quantity(duration, "time")
        sim = Simulator(self.net, self.dt)
        if V0:
            V = self.net.V0.copy()
            for name, u in V0.items():
                i = self.index(name)
                V[i] = self.net.E_r[i] + quantity(u, "voltage")
            h = None
            if len(self.net.nap_idx):
                h = h_inf(self.net.nap_par, V[self.net.nap_idx])
            sim.set_state(V=V, h=h)
        stims = _stimuli(drive, self.net.input_names)
        rec_idx = (
            sim.record_indices([glob.escape(p) for r in record for p in self.resolve(r)])
            if record
            else np.arange(self.net.n_neurons, dtype=np.int64)
        )
        names = [self.net.names[i] for i in rec_idx]
        if plant is None:
            rec = sim.run(T, record=[glob.escape(n) for n in names], stimuli=stims, record_every=record_every)
            return Result(self, rec.t, names, rec.V, self.net.E_r[rec_idx].copy(), {})
        n = int(round(T / self.dt))
        t_steps = np.arange(n) * self.dt
        ch = channel_currents(stims, self.net.input_names, t_steps) if stims else None
        loop = Loop(self, sim)
        rows = n // record_every + 1
        out = np.empty((rows, len(rec_idx)))
        out[0] = sim.V[rec_idx]
        times = np.arange(rows) * record_every * self.dt
        ptr, idx = self.net.ch_ptr, self.net.ch_idx
        base = np.zeros(self.net.n_neurons)
        r = 1
        for k in range(n):
            base[:] = 0.0
            if ch is not None:
                for c in range(len(self.net.input_names)):
                    base[idx[ptr[c] : ptr[c + 1]]] += ch[k, c]
            loop.t = k * self.dt
            plant(loop)
            sim.I_ext[:] = base + loop.I
            sim.advance(1)
            if (k + 1) % record_every == 0:
                out[r] = sim.V[rec_idx]
                r += 1
        logs = {key: np.asarray(v) for key, v in loop._logs.items()}
        return Result(self, times[:r], names, out[:r], self.net.E_r[rec_idx].copy(), logs, t_steps)


def _window(t: np.ndarray, between: tuple[Any, Any] | None, default_last: float | None = None) -> np.ndarray:
    if between is None:
        if default_last is None:
            return np.ones(len(t), dtype=bool)
        t1 = t[-1]
        return t >= t1 - default_last * (t1 - t[0])
    a = -math.inf if between[0] is None else quantity(between[0], "time")
    b = math.inf if between[1] is None else quantity(between[1], "time")
    return (t >= a) & (t <= b)


class Result:
    """Recorded traces of one harness run, with measurements and assertions on named outputs.

    Attributes:
        harness: the harness that ran (it resolves names).
        t: sample times [ms].
        names: recorded neurons, one column each.
        V: membrane potentials [mV], shape (samples, neurons).
        E_r: resting potential [mV] of each recorded neuron.
        logs: the plant's logged variables, key → one value per neural step.
        log_t: times [ms] of the logged values (None without a plant).
    """

    def __init__(
        self,
        harness: Harness,
        t: np.ndarray,
        names: list[str],
        V: np.ndarray,
        E_r: np.ndarray,
        logs: dict[str, np.ndarray],
        log_t: np.ndarray | None = None,
    ) -> None:
        self.harness = harness
        self.t = t
        self.names = names
        self.V = V
        self.E_r = E_r
        self.logs = logs
        self.log_t = log_t

    # ------------------------------------------------------------------ traces
    def _col(self, name: str) -> int:
        ns = self.harness.resolve(name)
        if len(ns) != 1:
            raise KeyError(f"'{name}' stands for {len(ns)} neurons; name one of them")
        try:
            return self.names.index(ns[0])
        except ValueError:
            raise KeyError(f"'{name}' ({ns[0]}) was not recorded") from None

    def v(self, name: str) -> np.ndarray:
        """Absolute membrane potential (mV) of a port or neuron."""
        return self.V[:, self._col(name)]

    def u(self, name: str) -> np.ndarray:
        """Membrane potential relative to rest (mV)."""
        c = self._col(name)
        return self.V[:, c] - self.E_r[c]

    def trace(self, key: str) -> np.ndarray:
        """A plant variable logged with ``loop.log`` (one value per step, times ``log_t``)."""
        return self.logs[key]

    def _x(self, name: str, relative_to_rest: bool) -> np.ndarray:
        if name in self.logs and self.log_t is not None:
            return np.interp(self.t, self.log_t, self.logs[name])
        return self.u(name) if relative_to_rest else self.v(name)

    # ------------------------------------------------------------------ measurements
    def value_at(self, name: str, time: Any, relative_to_rest: bool = True) -> float:
        """Value (mV) at a time (linear interpolation)."""
        return float(np.interp(quantity(time, "time"), self.t, self._x(name, relative_to_rest)))

    def steady(
        self, name: str, between: tuple[Any, Any] | None = None, relative_to_rest: bool = True
    ) -> float:
        """Mean over ``between`` (default: the last 10 % of the run)."""
        w = _window(self.t, between, 0.1)
        return float(np.mean(self._x(name, relative_to_rest)[w]))

    def slope(self, name: str, between: tuple[Any, Any] | None = None) -> float:
        """Least-squares slope (mV/ms) over ``between``."""
        w = _window(self.t, between)
        return float(np.polyfit(self.t[w], self._x(name, True)[w], 1)[0])

    def peak(
        self, name: str, between: tuple[Any, Any] | None = None, relative_to_rest: bool = True, sign: int = 1
    ) -> tuple[float, float]:
        """(value, time) of the maximum (``sign=-1``: minimum) over ``between``, parabola-refined."""
        w = np.nonzero(_window(self.t, between))[0]
        x = self._x(name, relative_to_rest)[w] * sign
        k = int(np.argmax(x))
        t = self.t[w]
        if 0 < k < len(x) - 1:
            y0, y1, y2 = x[k - 1], x[k], x[k + 1]
            den = y0 - 2 * y1 + y2
            off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            step = t[k + 1] - t[k]
            return float(sign * (y1 - 0.25 * (y0 - y2) * off)), float(t[k] + off * step)
        return float(sign * x[k]), float(t[k])

    def bounds(self, name: str, between: tuple[Any, Any] | None = None) -> tuple[float, float]:
        """(min, max) relative to rest over ``between``."""
        x = self._x(name, True)[_window(self.t, between)]
        return float(np.min(x)), float(np.max(x))

    def rising(self, name: str, level: Any = None, between: tuple[Any, Any] | None = None) -> np.ndarray:
        """Times of upward crossings of ``level`` (mV rel. rest; default mid-way between min and max)."""
        w = _window(self.t, between)
        x = self._x(name, True)[w]
        lv = 0.5 * (float(np.max(x)) + float(np.min(x))) if level is None else quantity(level, "voltage")
        return crossings(self.t[w], x, lv, "up")

    def period(
        self, name: str, level: Any = None, between: tuple[Any, Any] | None = None, min_cycles: int = 2
    ) -> float:
        """Mean period (ms) between upward crossings; NaN with fewer than ``min_cycles`` cycles."""
        up = self.rising(name, level, between)
        if len(up) < min_cycles + 1:
            return math.nan
        return float(np.mean(np.diff(up)))

    def phase(self, ref: str, other: str, level: Any = None, between: tuple[Any, Any] | None = None) -> float:
        """Mean phase (0…1) of ``other``'s rising crossings within ``ref``'s cycles."""
        a = self.rising(ref, level, between)
        b = self.rising(other, level, between)
        ph = []
        for k in range(len(a) - 1):
            inside = b[(b >= a[k]) & (b < a[k + 1])]
            if len(inside):
                ph.append((inside[0] - a[k]) / (a[k + 1] - a[k]))
        if not ph:
            return math.nan
        ang = np.angle(np.mean(np.exp(2j * np.pi * np.asarray(ph))))
        return float((ang / (2 * np.pi)) % 1.0)

    # ------------------------------------------------------------------ assertions
    @staticmethod
    def _check(what: str, measured: float, expected: float, tol: float, unit: str) -> float:
        if not (math.isfinite(measured) and abs(measured - expected) <= tol):
            raise HarnessAssertionError(
                f"{what}: measured {measured:.6g} {unit}, expected {expected:.6g} ± {tol:.3g} {unit}",
                measured,
                expected,
            )
        return measured

    def assert_steady(
        self,
        name: str,
        value: Any,
        tol: Any = "0.5 mV",
        between: tuple[Any, Any] | None = None,
        relative_to_rest: bool = True,
    ) -> float:
        """The mean over ``between`` (default last 10 %) is ``value`` ± ``tol``; returns it."""
        exp = quantity(value, "voltage")
        got = self.steady(name, between, relative_to_rest)
        return self._check(f"steady state of '{name}'", got, exp, _tol(tol, exp, "voltage"), "mV")

    def assert_slope(
        self, name: str, value: Any, tol: Any = "2 %", between: tuple[Any, Any] | None = None
    ) -> float:
        """The least-squares slope over ``between`` is ``value`` (mV/ms) ± ``tol``."""
        exp = quantity(value, "voltage_rate")
        got = self.slope(name, between)
        return self._check(f"slope of '{name}'", got, exp, _tol(tol, exp, "voltage_rate"), "mV/ms")

    def assert_peak(
        self,
        name: str,
        value: Any = None,
        time: Any = None,
        tol: Any = "5 %",
        time_tol: Any = "5 %",
        between: tuple[Any, Any] | None = None,
        time_from: Any = 0.0,
    ) -> tuple[float, float]:
        """The peak over ``between`` has ``value`` ± ``tol`` and occurs ``time`` ± ``time_tol`` after
        ``time_from``; returns (value, time since ``time_from``)."""
        v, t = self.peak(name, between)
        t -= quantity(time_from, "time")
        if value is not None:
            exp = quantity(value, "voltage")
            self._check(f"peak of '{name}'", v, exp, _tol(tol, exp, "voltage"), "mV")
        if time is not None:
            exp = quantity(time, "time")
            self._check(f"peak time of '{name}'", t, exp, _tol(time_tol, exp, "time"), "ms")
        return v, t

    def assert_period(
        self,
        name: str,
        value: Any,
        tol: Any = "10 %",
        level: Any = None,
        between: tuple[Any, Any] | None = None,
    ) -> float:
        """The mean oscillation period over ``between`` is ``value`` ± ``tol``."""
        exp = quantity(value, "time")
        got = self.period(name, level, between)
        return self._check(f"period of '{name}'", got, exp, _tol(tol, exp, "time"), "ms")

    def assert_phase(
        self,
        ref: str,
        other: str,
        value: float,
        tol: float = 0.05,
        level: Any = None,
        between: tuple[Any, Any] | None = None,
    ) -> float:
        """``other`` rises at phase ``value`` (0…1, circular) of ``ref``'s cycle, ± ``tol``."""
        got = self.phase(ref, other, level, between)
        d = (got - value + 0.5) % 1.0 - 0.5 if math.isfinite(got) else math.nan
        self._check(f"phase of '{other}' in '{ref}' cycle", value + d, value, tol, "cycles")
        return got

    def assert_bound(
        self, name: str, lo: Any = None, hi: Any = None, between: tuple[Any, Any] | None = None
    ) -> tuple[float, float]:
        """``lo ≤ U ≤ hi`` (mV rel. rest) throughout ``between``; returns (min, max)."""
        mn, mx = self.bounds(name, between)
        if lo is not None and mn < quantity(lo, "voltage"):
            raise HarnessAssertionError(f"'{name}' fell to {mn:.6g} mV < {lo} over {between}", mn, lo)
        if hi is not None and mx > quantity(hi, "voltage"):
            raise HarnessAssertionError(f"'{name}' rose to {mx:.6g} mV > {hi} over {between}", mx, hi)
        return mn, mx

    def assert_oscillates(
        self, name: str, between: tuple[Any, Any] | None = None, min_swing: Any = "5 mV"
    ) -> float:
        """At least two full cycles with a swing ≥ ``min_swing``; returns the period."""
        mn, mx = self.bounds(name, between)
        per = self.period(name, None, between)
        if mx - mn < quantity(min_swing, "voltage") or not math.isfinite(per):
            raise HarnessAssertionError(
                f"'{name}' does not oscillate over {between}: swing {mx - mn:.3g} mV, period {per}",
                per,
                None,
            )
        return per

    def assert_locked(
        self, name: str, between: tuple[Any, Any] | None = None, max_swing: Any = "1 mV"
    ) -> float:
        """No oscillation: the swing over ``between`` stays below ``max_swing``; returns the mean."""
        mn, mx = self.bounds(name, between)
        if mx - mn > quantity(max_swing, "voltage"):
            raise HarnessAssertionError(
                f"'{name}' is not locked over {between}: swings {mn:.3g}…{mx:.3g} mV", mx - mn, max_swing
            )
        return float(self.steady(name, between))
