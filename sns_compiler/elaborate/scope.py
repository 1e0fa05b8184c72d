"""Scopes: which definitions a body sees and which parameters a value is evaluated with.

There is one rule for the parameter scope of a value (:meth:`Scopes.env_of`): a value sees the
parameters of the body it is *written* in. A statement field or a template-local type sees its
instance's parameters; a type written at the top level of a file sees that file's parameters
(``params``, the imported ``params: true`` files, and for the root file the ``--param`` values).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..errors import ErrorCollector, did_you_mean
from ..loader import Def, Source
from ..units import Quantity
from ..yamlio import Marks
from .results import Frame, Raw

BUILTIN_NEURON = "nonspiking"


def cli_source(src: Source, overrides: dict[str, str]) -> tuple[Source, dict[str, Raw]]:
    """``--param NAME=VALUE`` values as raws of a source named '--param' (column = the VALUE's)."""
    marks = Marks("--param")
    cli = Source(Path("--param"), "--param", src.model, marks, "")
    given: dict[str, Raw] = {}
    for k, v in overrides.items():
        marks.values[("params", k)] = (1, len(k) + 2)
        marks.keys[("params", k)] = (1, 1)
        given[k] = Raw(v, cli, ("params", k))
    return cli, given


class Scopes:
    """Definition lookup and parameter scopes (a part of the Elaborator)."""

    root: Source
    errors: ErrorCollector
    file_envs: dict[Path, dict[str, Quantity]]
    root_overrides: dict[str, str]
    #: every parameter scope in creation order, with the function that evaluates it again
    env_steps: list[tuple[dict[str, Quantity], Callable[[], dict[str, Quantity]]]]

    def env_of(self, raw: Raw, frame: Frame) -> dict[str, Quantity]:
        """The parameters ``raw`` is evaluated with: those of the body it is written in."""
        if raw.src is frame.src and raw.path[: len(frame.path)] == frame.path:
            return frame.env
        return self.file_env(raw.src)

    def file_env(self, src: Source) -> dict[str, Quantity]:
        """The parameters of a file's top level (evaluated once per file)."""
        if src.path in self.file_envs:
            return self.file_envs[src.path]
        env = self._file_env_values(src)
        self.file_envs[src.path] = env
        self.env_steps.append((env, lambda: self._file_env_values(src)))
        return env

    def _file_env_values(self, src: Source) -> dict[str, Quantity]:
        given: dict[str, Raw] = {}
        if src is self.root and self.root_overrides:
            # --param values are reported at the command line, column = offset in NAME=VALUE
            _, given = cli_source(src, self.root_overrides)
        shared: dict[str, Quantity] = {}
        origin: dict[str, Source] = {}
        scope = src.scope
        for child, ipath in scope.param_sources if scope is not None else ():
            for name, q in self.file_env(child).items():
                if name in src.model.params:
                    self.errors.add(
                        src.loc(("params", name), key=True),
                        f"parameter '{name}' is also imported from {child.display}",
                        "distinct names",
                        (f"imported at {src.loc(ipath)}",),
                    )
                elif name in shared and (shared[name].value != q.value or shared[name].dim != q.dim):
                    self.errors.add(
                        src.loc(ipath),
                        f"parameter '{name}' is imported with two values "
                        f"({origin[name].display}: {shared[name]}, {child.display}: {q})",
                        "one value per name",
                    )
                else:
                    shared[name], origin[name] = q, child
        return self.param_env(  # type: ignore[attr-defined]
            src.model.params, src, ("params",), given, {}, (), src.loc(()), src.display, shared
        )

    # ---------------------------------------------------------------- lookup
    def lookup(self, frame: Frame, kind: str, name: str, raw: Raw) -> Def | None:
        """Find a neuron type, synapse type or template by name, as seen from a body.

        A definition local to the body wins over one of its file or the files that file imports.
        An unknown name is added to the error collector (with the closest known name and, when
        there are few, the list of known ones).

        Args:
            frame: the body the name is written in.
            kind: ``neuron_types``, ``synapse_types`` or ``templates``.
            name: the name as written.
            raw: the field that names it (its position is where an error is reported).

        Returns:
            The definition, or None when the name is unknown.
        """
        if name in frame.local.get(kind, {}):
            return frame.local[kind][name]
        assert frame.src.scope is not None
        d = frame.src.scope.lookup(kind, name)
        if d is None:
            known = set(frame.local.get(kind, {})) | set(frame.src.scope.names(kind))
            if kind == "neuron_types":
                known.add(BUILTIN_NEURON)
            label = {"neuron_types": "neuron type", "synapse_types": "synapse type", "templates": "template"}[
                kind
            ]
            self.errors.add(
                raw.loc,
                f"unknown {label} '{name}'{did_you_mean(name, known)}",
                f"a {label} defined in this file or an imported one"
                + (f" (known: {', '.join(sorted(known))})" if 0 < len(known) <= 12 else ""),
                frame.chain,
            )
        return d

    def _type_fields(self, frame: Frame, kind: str, name: str, raw: Raw) -> tuple[dict[str, Raw], Def | None]:
        """Merged fields of a type and its ``extends`` chain (child wins), with their positions."""
        fields: dict[str, Raw] = {}
        chain: list[Def] = []
        current_name, current_raw, current_frame = name, raw, frame
        first: Def | None = None
        seen: set[int] = set()
        while True:
            if (
                kind == "neuron_types"
                and current_name == BUILTIN_NEURON
                and self._lookup_quiet(current_frame, kind, current_name) is None
            ):
                break
            d = self.lookup(current_frame, kind, current_name, current_raw)
            if d is None:
                return fields, None
            if id(d) in seen:
                self.errors.add(
                    d.loc,
                    f"type '{current_name}' extends itself",
                    "an 'extends' chain without cycles",
                    frame.chain,
                )
                return fields, None
            seen.add(id(d))
            first = first or d
            chain.append(d)
            if d.model.extends is None:
                break
            current_raw = Raw(d.model.extends, d.src, d.path + ("extends",))
            current_name = d.model.extends
            current_frame = Frame(
                frame.prefix,
                d.src,
                frame.body,
                frame.path,
                frame.env,
                frame.chain,
                local={} if d.src is not frame.src else frame.local,
            )
        for d in reversed(chain):
            for fname, value in d.model:
                if fname in ("extends", "doc") or value is None:
                    continue
                if fname == "nap":
                    for nf, nv in value:
                        if nv is not None and nf in d.model.nap.model_fields_set | {"G_Na"}:
                            fields[f"nap.{nf}"] = Raw(nv, d.src, d.path + ("nap", nf))
                    fields.setdefault("nap", Raw(True, d.src, d.path + ("nap",)))
                    continue
                if fname in d.model.model_fields_set:
                    fields[fname] = Raw(value, d.src, d.path + (fname,))
        return fields, first

    def _lookup_quiet(self, frame: Frame, kind: str, name: str) -> Def | None:
        if name in frame.local.get(kind, {}):
            return frame.local[kind][name]
        assert frame.src.scope is not None
        return frame.src.scope.lookup(kind, name)
