"""The Elaborator: walks the root body and its instances through the registered builders and
assembles a :class:`sns_compiler.graph.NetworkGraph`; and its value-only replay.

State lives in a :class:`.results.NeuronTable`, the pending synapse statements and the
instances; the parts are mixins, each its own module: quantities and parameters
(:mod:`.quantities`), scopes and lookup (:mod:`.scope`), references (:mod:`.references`),
synapse values (:mod:`.synapses`), inputs and stimuli (:mod:`.network_io`). Statements and
patterns are built by the functions registered in :mod:`.builders`.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import fileio
from ..errors import ErrorCollector, Loc, SNSError, did_you_mean
from ..graph import InstanceInfo, NetworkGraph
from ..loader import Def, Loader, Source
from ..models import Body
from ..units import Quantity
from .builders import STATEMENTS
from .network_io import NetworkIO
from .quantities import Quantities, _rule_functions, _RuleContext
from .references import References
from .results import Frame, NeuronTable, PendingSynapses, Raw, fill_block
from .scope import Scopes, cli_source
from .synapses import SynapseValues


def split_overrides(params: Mapping[str, Any] | None) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """``--param`` values: ``NAME`` for the root file, ``inst.path.NAME`` for an instance."""
    root: dict[str, str] = {}
    inst: dict[str, dict[str, str]] = {}
    for k, v in (params or {}).items():
        if "." in k:
            path, name = k.rsplit(".", 1)
            inst.setdefault(path, {})[name] = v
        else:
            root[k] = v
    return root, inst


class Elaborator(Quantities, Scopes, References, SynapseValues, NetworkIO):
    """Turns a loaded root Source into a NetworkGraph.

    ``overrides`` are ``--param`` values: ``NAME=VALUE`` for a parameter of the root file,
    ``inst.path.NAME=VALUE`` for a parameter of one template instance (as if written in its
    ``params``).
    """

    def __init__(self, loader: Loader, root: Source, overrides: Mapping[str, Any] | None = None):
        self.loader = loader
        self.root = root
        self.overrides = dict(overrides or {})
        self.root_overrides, self.instance_overrides = split_overrides(self.overrides)
        self.errors = ErrorCollector()
        self.rule_ctx = _RuleContext()
        self.functions = _rule_functions(self.rule_ctx)
        self.table = NeuronTable()
        self.pending: list[PendingSynapses] = []
        self.instances: dict[str, InstanceInfo] = {}
        self.instance_envs: dict[str, dict[str, Quantity]] = {}
        self.file_envs: dict[Path, dict[str, Quantity]] = {}
        self.env_steps: list[tuple[dict[str, Quantity], Callable[[], dict[str, Quantity]]]] = []
        #: (seed function, seed drawn with) of every random pattern
        self.seed_steps: list[tuple[Callable[[], int | None], int]] = []
        self.poisoned: dict[int, set[str]] = {}
        self._template_stack: list[int] = []
        self.n_synapses = 0
        self.n_instances = 0
        self._sizes: dict[int, tuple[int, int]] = {}
        self._top: Frame | None = None
        #: revalue() rewrites the parameter scopes in place: one value change at a time
        self.lock = threading.Lock()

    # ---------------------------------------------------------------- bodies
    def run(self) -> NetworkGraph:
        """Elaborate the whole network (SNSError with every problem found)."""
        src = self.root
        assert src.scope is not None
        neurons, instances = self._body_size(src.model, src.scope, ())
        for name, value in (("neurons", neurons), ("instances", instances)):
            if value > fileio.limit(name):
                raise fileio.limit_error(src.loc(()), name, f"the network's {value:,} {name}")
        env = self.file_env(src)
        frame = Frame("", src, src.model, (), env, ())
        self._top = frame
        self.body(frame)
        self._check_instance_overrides()
        graph = self.finish(frame)
        self.errors.raise_if_any()
        return graph

    def body(self, frame: Frame) -> None:
        """Build one body: template-local types, then each statement kind's builder in turn."""
        body = frame.body
        frame.local = {"neuron_types": {}, "synapse_types": {}, "templates": {}}
        if frame.path:  # template-local types
            for kind in ("neuron_types", "synapse_types"):
                for name, model in getattr(body, kind).items():
                    frame.local[kind][name] = Def(kind, name, model, frame.src, frame.path + (kind, name))
        for kind, build in STATEMENTS.items():
            items = getattr(body, kind)
            for key, spec in items.items() if isinstance(items, dict) else enumerate(items):
                build(self, frame, key, spec)

    def instance_given(self, path: str) -> dict[str, Raw]:
        """``--param inst.path.NAME=VALUE`` values for instance ``path``, as given parameters."""
        given = self.instance_overrides.get(path)
        if not given:
            return {}
        _, raws = cli_source(self.root, {f"{path}.{k}": v for k, v in given.items()})
        return {k: raws[f"{path}.{k}"] for k in given}

    def _check_instance_overrides(self) -> None:
        for path, given in self.instance_overrides.items():
            if path not in self.instances:
                _, raws = cli_source(self.root, {f"{path}.{k}": v for k, v in given.items()})
                name = f"{path}.{next(iter(given))}"
                self.errors.add(
                    raws[name].src.marks.loc(raws[name].path, key=True),
                    f"--param {name}: no instance '{path}'{did_you_mean(path, self.instances)}",
                    "NAME=VALUE for a root parameter or inst.path.NAME=VALUE for an instance's",
                )

    def _template_size(self, tdef: Def, stack: tuple[int, ...]) -> tuple[int, int]:
        """(neurons, instances) that one instance of ``tdef`` creates below itself (memoised)."""
        key = id(tdef)
        if key in self._sizes:
            return self._sizes[key]
        if key in stack or len(stack) > fileio.limit("template_depth"):
            return 0, 0  # a cycle or too deep: reported when instantiated
        assert tdef.src.scope is not None
        size = self._body_size(tdef.model, tdef.src.scope, stack + (key,))
        self._sizes[key] = size
        return size

    def _body_size(self, body: Body, scope: Any, stack: tuple[int, ...]) -> tuple[int, int]:
        neurons = sum(1 if n.count is None else n.count for n in body.neurons.values())
        instances = 0
        for spec in body.instances.values():
            sub = scope.lookup("templates", spec.template)
            if sub is None:
                continue
            n, i = self._template_size(sub, stack)
            neurons += n
            instances += 1 + i
        return neurons, instances

    def _count_synapses(self, frame: Frame, loc: Loc, n: int, what: str = "") -> None:
        """Count a statement's synapses before they are built; past the limit, stop at once."""
        self.n_synapses += n
        if self.n_synapses > fileio.limit("synapses"):
            found = f"{what} ({n:,} synapses)" if what else f"{self.n_synapses:,} synapses"
            err = fileio.limit_error(loc, "synapses", found)
            raise err.with_note(frame.chain[-1]) if frame.chain else err

    def _pairs(
        self, frame: Frame, loc: Loc, arr: np.ndarray, pre: np.ndarray, post: np.ndarray, g: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
        if arr.size and (
            arr[:, 0].min() < 0
            or arr[:, 0].max() >= len(pre)
            or arr[:, 1].min() < 0
            or arr[:, 1].max() >= len(post)
        ):
            self.errors.add(
                loc,
                f"connection index out of range (groups have {len(pre)} and {len(post)} neurons)",
                f"pre in 0..{len(pre) - 1}, post in 0..{len(post) - 1}",
                frame.chain,
            )
            return None
        return pre[arr[:, 0]], post[arr[:, 1]], g

    # ---------------------------------------------------------------- finish
    def finish(self, top: Frame) -> NetworkGraph:
        """The graph from the built tables: synapse values, inputs, stimuli, record, settings."""
        cols, nap = self.table.arrays()
        self.table.release()
        arrays, type_names, stmt_locs, _ = self.resolve_synapses(cols, nap)
        pre, post, g, E_syn, E_lo, E_hi, styp, sstmt = arrays
        self._check_duplicates(pre, post, styp, sstmt, stmt_locs, type_names)
        inputs = self.inputs(top)
        stimuli = self.stimuli(inputs)
        record = self.record_patterns()
        dt, duration = self.simulation()
        sources = {s.display: s.digest for s in sorted(self.loader.sources.values(), key=lambda s: s.display)}
        t = self.table
        return NetworkGraph(
            names=t.names,
            neurons=cols,
            nap=nap,
            neuron_type=t.types,
            neuron_instance=t.instances,
            neuron_loc=t.locs,
            pre=pre.astype(np.int64),
            post=post.astype(np.int64),
            syn={"g_max": g, "E_syn": E_syn, "E_lo": E_lo, "E_hi": E_hi},
            syn_type=styp.astype(np.int32),
            syn_stmt=sstmt.astype(np.int32),
            syn_type_names=type_names,
            syn_stmt_locs=stmt_locs,
            instances=self.instances,
            inputs=inputs,
            stimuli=stimuli,
            record=record,
            dt=dt,
            duration=duration,
            sources=sources,
            params={k: str(v) for k, v in self.file_env(self.root).items()},
            syn_stmt_instances=[ps.frame.instance for ps in self.pending],
            elaborator=self,
        )

    # ---------------------------------------------------------------- values only
    def revalue(self, overrides: Mapping[str, Any], base: NetworkGraph) -> NetworkGraph | str:
        """The graph with new ``--param`` values, computed without building the network again:
        every parameter scope, neuron statement and synapse statement is evaluated again, in
        the order of the first run, with the structure (neurons, pairs, classes of types) kept.

        Returns the reason (a string) instead when the values cannot be applied alone: an error
        (re-elaborate to report it), or a random pattern whose seed changes with them.
        """
        self.overrides = dict(overrides)
        self.root_overrides, self.instance_overrides = split_overrides(self.overrides)
        unknown = sorted(set(self.instance_overrides) - set(self.instances))
        if unknown:
            return f"no instance '{unknown[0]}'"
        self.errors = ErrorCollector()
        self.poisoned = {}
        for env, values in self.env_steps:
            new = values()
            env.clear()
            env.update(new)
        if self.errors.diagnostics:
            return "a parameter does not evaluate"
        for seed_of, seed in self.seed_steps:
            if seed_of() != seed:
                return "a random pattern's seed depends on the changed values"
        cols, nap = base.neurons, base.nap
        cols = {f: a.copy() for f, a in cols.items()}
        nap = {f: a.copy() for f, a in nap.items()}
        for block in self.table.blocks:
            values = block.compute()
            if values is None:
                return "a neuron value does not evaluate"
            fill_block(cols, nap, block, values)
        arrays, type_names, stmt_locs, _ = self.resolve_synapses(cols, nap)
        if self.errors.diagnostics:
            return "a synapse value does not evaluate"
        pre, post, g, E_syn, E_lo, E_hi, styp, sstmt = arrays
        if not (np.array_equal(pre, base.pre) and np.array_equal(post, base.post)):
            return "the synapses changed"  # cannot happen without an error; checked all the same
        inputs = {}
        for name, ch in base.inputs.items():
            scale = self.input_scale(name)
            if scale is None:
                return "an input scale does not evaluate"
            inputs[name] = replace(ch, scale=scale)
        instances = {
            p: replace(info, params={k: str(v) for k, v in self.instance_envs[p].items()})
            for p, info in base.instances.items()
        }
        return replace(
            base,
            neurons=cols,
            nap=nap,
            syn={"g_max": g, "E_syn": E_syn, "E_lo": E_lo, "E_hi": E_hi},
            syn_type=styp.astype(np.int32),
            syn_stmt=sstmt.astype(np.int32),
            instances=instances,
            inputs=inputs,
            params={k: str(v) for k, v in self.file_env(self.root).items()},
        )


def elaborate_source(loader: Loader, root: Source, params: Mapping[str, Any] | None = None) -> NetworkGraph:
    """Flatten a loaded source (from :meth:`Loader.load` or :meth:`Loader.add_source`).

    Args:
        loader: the loader that read ``root`` (and its imports).
        root: the root file.
        params: parameter overrides, as for ``elaborate``.

    Raises:
        SNSError: every problem found in the files (each at its file:line:col), or templates
            nested deeper than the interpreter's stack allows.
    """
    old = sys.getrecursionlimit()
    # each template level costs a few Python frames: make room for the configured depth
    sys.setrecursionlimit(max(old, 12 * fileio.limit("template_depth") + 2000))
    try:
        return Elaborator(loader, root, params).run()
    except RecursionError:
        raise SNSError.at(
            root.loc(()),
            "templates are nested too deeply for the interpreter's stack",
            f"a shallower template hierarchy (or a lower {fileio.LIMITS['template_depth'][0]})",
        ) from None
    finally:
        sys.setrecursionlimit(old)


def elaborate(root_path: str | Path, params: Mapping[str, Any] | None = None) -> NetworkGraph:
    """Load a network file with its imports and flatten it.

    Args:
        root_path: the network YAML file.
        params: ``NAME`` → value for the root file's parameters, ``inst.path.NAME`` → value for
            a template instance's (values are expressions with units, as in a file).

    Returns:
        The flattened network in canonical units (mV, nA, µS, nF, ms).

    Raises:
        SNSError: on any problem in the file or its imports, all of them in one error, each at
            its file:line:col.
    """
    loader = Loader()
    root = loader.load(root_path)
    return elaborate_source(loader, root, params)
