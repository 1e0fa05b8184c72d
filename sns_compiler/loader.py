"""Read network files: parse, validate against the models, follow imports, build name scopes.

Each file is read once (by resolved path). An import cycle is an error naming the cycle. A
definition that arrives twice under the same name must be identical, or both places are named.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from . import fileio
from .errors import Diagnostic, ErrorCollector, Loc, SNSError, did_you_mean
from .models import NetworkFile
from .validation import validate
from .yamlio import Marks, PathKey, load_yaml

KINDS = ("neuron_types", "synapse_types", "templates")
"""The kinds of named definition a file can hold and import (the keys of ``Scope.defs``)."""


@dataclass
class Source:
    """One parsed, validated file.

    Attributes:
        path: the resolved path (for an in-memory source: ``<display>`` in its base directory).
        display: the name errors give for the file (relative to the working directory if inside).
        model: the validated content.
        marks: line and column of every value, for error messages.
        digest: SHA-256 of the file's text (hex).
        scope: the definitions the file sees; set once its imports are loaded.
    """

    path: Path
    display: str
    model: NetworkFile
    marks: Marks
    digest: str
    scope: Scope | None = None

    def loc(self, path: PathKey, key: bool = False) -> Loc:
        """File, line and column of the value at a YAML path (of its key when ``key`` is true)."""
        return self.marks.loc(path, key=key)


@dataclass
class Def:
    """A named definition (neuron type, synapse type, template) and where it was written."""

    kind: str
    name: str
    model: Any
    src: Source
    path: PathKey

    @property
    def loc(self) -> Loc:
        """File, line and column of the definition's name (its key in the file)."""
        return self.src.loc(self.path, key=True)


@dataclass
class Scope:
    """The definitions visible in one file: its own and those it imports."""

    src: Source
    defs: dict[str, dict[str, Def]] = field(default_factory=lambda: {k: {} for k in KINDS})
    #: imported files whose top-level params this file shares (``imports: [{path, params: true}]``)
    param_sources: list[tuple[Source, PathKey]] = field(default_factory=list)

    def lookup(self, kind: str, name: str) -> Def | None:
        """The definition of ``kind`` (one of ``KINDS``) called ``name`` here, or None.

        Imported names carry their alias prefix (``alias.name``) when the import gave one.
        """
        return self.defs[kind].get(name)

    def names(self, kind: str) -> list[str]:
        """Every name of ``kind`` (one of ``KINDS``) visible in the file, sorted."""
        return sorted(self.defs[kind])


def _same(a: Def, b: Def) -> bool:
    return a.model.model_dump(by_alias=True) == b.model.model_dump(by_alias=True)


class Loader:
    """Loads a root file and everything it imports."""

    def __init__(self) -> None:
        self.sources: dict[Path, Source] = {}
        self._stack: list[Path] = []
        self.roots: list[Path] = []  # where imports may come from (see sns_compiler.fileio)

    def load(self, path: str | Path, display: str | None = None, loc: Loc | None = None) -> Source:
        """Load a file (and its imports) and return its Source with a built scope.

        A file already loaded (same resolved path) is returned as it is, not read again.

        Args:
            path: the network file.
            display: the name errors give for the file (default: ``path`` as given).
            loc: where the file was named (an import), for errors about reading it.

        Raises:
            SNSError: the file cannot be read, is not a mapping with a ``version``, fails
                validation, imports too deeply or in a cycle, imports a file that fails, or gets
                two different definitions under one name (all of a file's import problems in one
                error).
        """
        p = Path(path)
        name = display or str(path)
        problem = fileio._path_problem(str(path))
        if problem:
            raise SNSError.at(loc or Loc(name), f"cannot read network file: {problem}", "a YAML file path")
        try:
            resolved = p.resolve()
        except (RuntimeError, OSError):
            raise SNSError.at(loc or Loc(name), "the path is a symlink loop", "a YAML file") from None
        if not self.roots:
            self.roots = [resolved.parent, fileio.LIBRARY_DIR]
        if resolved in self.sources:
            return self.sources[resolved]
        if len(self._stack) >= fileio.limit("import_depth"):
            raise fileio.limit_error(loc, "import_depth", f"a chain of {len(self._stack) + 1} imports")
        data, marks = load_yaml(p, name, loc)
        if not isinstance(data, dict):
            raise SNSError.at(
                Loc(marks.file, 1, 1),
                f"a network file must be a mapping, found {type(data).__name__}",
                "keys such as 'version', 'neurons', 'synapses'",
            )
        if "version" not in data:
            # not a network file: report that alone, quoting none of its content
            raise SNSError.at(
                Loc(marks.file, 1, 1),
                "missing required key 'version'",
                "a 'version' entry (a network file starts with 'version: 1')",
            )
        model = validate(NetworkFile, data, marks)
        digest = hashlib.sha256(marks.text.encode("utf-8")).hexdigest()
        src = Source(resolved, marks.file, model, marks, digest)
        self._stack.append(resolved)
        try:
            src.scope = self._build_scope(src)
        finally:
            self._stack.pop()
        self.sources[resolved] = src
        return src

    def add_source(
        self,
        model: NetworkFile | dict[str, Any],
        marks: Marks | None,
        display: str,
        base: str | Path | None = None,
    ) -> Source:
        """An in-memory entry: a network given as a model, not a file (a front end such as an
        importer, or the test harness), with its imports loaded and its scope built.

        ``model`` is a :class:`NetworkFile` or plain data validated against it (schema errors at
        ``marks``' positions); ``marks`` holds the positions of its values in the front end's own
        source (``Marks.file`` is replaced by ``display``, so every error names that source and
        its line and column; ``None``: no positions, 1:1); ``base`` is the directory its imports
        and data files are relative to (default: the working directory). Adding the same display
        name twice is an error.
        """
        marks = replace(marks, file=display) if marks is not None else Marks(display)
        if not isinstance(model, NetworkFile):
            model = validate(NetworkFile, model, marks)
        folder = Path(base if base is not None else Path.cwd()).resolve()
        key = folder / f"<{display}>"  # never a file's resolved path
        if key in self.sources:
            raise SNSError.at(Loc(display, 1, 1), f"source '{display}' was added twice", "distinct names")
        if not self.roots:
            self.roots = [folder, fileio.LIBRARY_DIR]
        text = marks.text or model.model_dump_json(by_alias=True)
        digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
        src = Source(key, display, model, marks, digest)
        self._stack.append(key)
        try:
            src.scope = self._build_scope(src)
        finally:
            self._stack.pop()
        self.sources[key] = src
        return src

    def _build_scope(self, src: Source) -> Scope:
        scope = Scope(src)
        errors = ErrorCollector()
        # own definitions first
        for kind in KINDS:
            for name, model in getattr(src.model, kind).items():
                scope.defs[kind][name] = Def(kind, name, model, src, (kind, name))
        for i, spec in enumerate(src.model.imports):
            rel, alias = (spec, None) if isinstance(spec, str) else (spec.path, spec.as_)
            share_params = not isinstance(spec, str) and spec.params
            loc = src.loc(("imports", i))
            try:
                resolved = fileio.resolve_input(
                    src.path.parent,
                    rel,
                    loc,
                    self.roots,
                    "imported file",
                    "a path relative to this file",
                )
            except SNSError as exc:
                errors.extend(exc)
                continue
            if resolved in self._stack:
                cycle = self._stack[self._stack.index(resolved) :] + [resolved]
                names = " -> ".join(_short(c) for c in cycle)
                errors.add(loc, f"import cycle: {names}", "imports that form no cycle")
                continue
            try:
                child = self.load(resolved, _display(resolved), loc)
            except SNSError as exc:
                errors.extend(exc.with_note(f"imported from {loc}"))
                continue
            assert child.scope is not None
            if share_params:
                scope.param_sources.append((child, ("imports", i)))
            for kind in KINDS:
                for name, d in child.scope.defs[kind].items():
                    qname = f"{alias}.{name}" if alias else name
                    prev = scope.defs[kind].get(qname)
                    if prev is None:
                        scope.defs[kind][qname] = d
                    elif prev is d or _same(prev, d):
                        continue
                    else:
                        errors.diagnostics.append(
                            Diagnostic(
                                d.loc,
                                f"{kind[:-1].replace('_', ' ')} '{qname}' is defined differently "
                                "in two places",
                                "identical definitions or distinct names",
                                (f"other definition at {prev.loc}", f"imported by {loc}"),
                            )
                        )
        errors.raise_if_any()
        return scope


def _display(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def _short(p: Path) -> str:
    return _display(p)


def suggest_def(scope: Scope, kind: str, name: str) -> str:
    """A "did you mean" hint for an unknown name of ``kind`` in ``scope``: ``" (did you mean
    'x'?)"`` for a close visible name, or an empty string."""
    return did_you_mean(name, scope.names(kind))
