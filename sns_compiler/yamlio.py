"""Safe YAML loading that keeps the position of every node.

Only YAML's core types are built (no tag ever constructs a Python object). Duplicate keys, which
PyYAML silently lets the last one win, are errors. The result is plain data plus a
:class:`Marks` table from a path (tuple of keys and indices) to the node's position.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import fileio
from .errors import Diagnostic, Loc, SNSError, escape_controls

PathKey = tuple[str | int, ...]


@dataclass
class Marks:
    """Positions of values and keys in one YAML document."""

    file: str
    values: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    keys: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    quoted: set[PathKey] = field(default_factory=set)
    text: str = ""

    def text_loc(self, path: PathKey, offset: int) -> Loc:
        """Position of character ``offset`` inside the scalar at ``path`` (single-line scalars)."""
        base = self.loc(path)
        shift = 1 if tuple(path) in self.quoted else 0
        return Loc(base.file, base.line, base.col + shift + max(offset, 0))

    def loc(self, path: PathKey, key: bool = False) -> Loc:
        """Position of the value at ``path`` (or of its key); falls back to the nearest parent."""
        table = self.keys if key else self.values
        p = tuple(path)
        if p in table:
            return Loc(self.file, *table[p])
        while p:
            p = p[:-1]
            if p in self.values:
                return Loc(self.file, *self.values[p])
        return Loc(self.file, 1, 1)

    def sub(self, prefix: PathKey) -> Marks:
        """A view whose paths are relative to ``prefix``."""
        n = len(prefix)
        out = Marks(self.file)
        out.values = {k[n:]: v for k, v in self.values.items() if k[:n] == prefix}
        out.keys = {k[n:]: v for k, v in self.keys.items() if k[:n] == prefix}
        return out


class CoreLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 core-schema resolution of plain scalars.

    Only ``true``/``false`` (three spellings) are booleans, ``null``/``~``/empty are null, integers
    are decimal, ``0o`` octal or ``0x`` hex, floats are decimal with an optional exponent, ``.inf``
    or ``.nan``. YAML 1.1's ``yes``/``no``/``on``/``off``, sexagesimal ``1:00`` (60), ``1_000``,
    ``0b1`` and timestamps are plain strings, as in YAML 1.2 and JSON.

    Composing counts nodes (an alias counts once) and stops past the ``yaml_nodes`` limit, so that
    a huge document is refused before its node tree fills memory.
    """

    sns_nodes_left: int = 0
    sns_file: str = ""

    def compose_node(self, parent: Any, index: Any) -> Any:
        """PyYAML's node composition, counting nodes: raises SNSError at the node's line and
        column once more than ``sns_nodes_left`` nodes have been composed (the ``yaml_nodes`` limit;
        an alias counts once)."""
        self.sns_nodes_left -= 1
        if self.sns_nodes_left < 0:
            mark = self.peek_event().start_mark
            raise fileio.limit_error(
                Loc(self.sns_file, mark.line + 1, mark.column + 1), "yaml_nodes", "the number of YAML values"
            )
        return super().compose_node(parent, index)


CoreLoader.yaml_implicit_resolvers = {}
_BOOL_TRUE = ("true", "True", "TRUE")
_BOOL_FALSE = ("false", "False", "FALSE")
_NULL = ("", "~", "null", "Null", "NULL")
_INT_RE = re.compile(r"[-+]?[0-9]+\Z|0o[0-7]+\Z|0x[0-9a-fA-F]+\Z")
_FLOAT_RE = re.compile(
    r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?\Z|[-+]?\.(inf|Inf|INF)\Z|\.(nan|NaN|NAN)\Z"
)
CoreLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"(true|True|TRUE|false|False|FALSE)\Z"), list("tTfF")
)
CoreLoader.add_implicit_resolver(
    "tag:yaml.org,2002:null", re.compile(r"(~|null|Null|NULL|)\Z"), ["~", "n", "N", ""]
)
CoreLoader.add_implicit_resolver("tag:yaml.org,2002:int", _INT_RE, list("-+0123456789"))
CoreLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+0123456789."))
CoreLoader.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"<<\Z"), ["<"])
MAX_INT_DIGITS = 4000


def _scalar_value(tag: str, text: str) -> Any:
    """The value of a scalar under the core schema, or ValueError with what is wrong."""
    kind = tag.rsplit(":", 1)[1]
    if kind == "str":
        return text
    if kind == "null":
        if text in _NULL:
            return None
        raise ValueError(f"'{_short(text)}' is not null")
    if kind == "bool":
        if text in _BOOL_TRUE:
            return True
        if text in _BOOL_FALSE:
            return False
        raise ValueError(f"'{_short(text)}' is not a boolean (true or false)")
    if kind == "int":
        if not _INT_RE.match(text):
            raise ValueError(f"'{_short(text)}' is not an integer")
        if len(text) > MAX_INT_DIGITS:
            raise ValueError(f"an integer of {len(text)} digits is too long (at most {MAX_INT_DIGITS})")
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text)
    if kind == "float":
        if _INT_RE.match(text) and not text.startswith(("0o", "0x")) and len(text) <= MAX_INT_DIGITS:
            return float(int(text))
        if not _FLOAT_RE.match(text) or len(text) > MAX_INT_DIGITS:
            raise ValueError(f"'{_short(text)}' is not a number")
        low = text.lower()
        if low.endswith(".inf"):
            return float("-inf") if low.startswith("-") else float("inf")
        if low == ".nan":
            return float("nan")
        return float(text)
    raise ValueError(f"YAML tag '{tag}' is not allowed")  # pragma: no cover


def _short(text: str, n: int = 40) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _pos(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


_ALLOWED_SCALARS = {f"tag:yaml.org,2002:{k}" for k in ("str", "int", "float", "bool", "null")}


def _construct_scalar(loader: yaml.SafeLoader, node: yaml.ScalarNode, marks: Marks) -> Any:
    tag = node.tag
    if tag in _ALLOWED_SCALARS:
        try:
            return _scalar_value(tag, node.value)
        except ValueError as exc:
            raise SNSError.at(
                Loc(marks.file, *_pos(node)), f"YAML value error: {exc}", "a value that matches its tag"
            ) from None
    raise SNSError.at(
        Loc(marks.file, *_pos(node)),
        f"YAML tag '{escape_controls(tag)}' is not allowed",
        "plain YAML values (strings, numbers, booleans, lists, mappings)",
    )


def _expanded_size(root: yaml.Node) -> int:
    """Number of values the document has with every alias expanded (memoised: linear time)."""
    memo: dict[int, int] = {}

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in memo:
            return memo[key]
        if isinstance(node, yaml.MappingNode):
            n = 1 + sum(size(k) + size(v) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            n = 1 + sum(size(v) for v in node.value)
        else:
            n = 1
        memo[key] = n
        return n

    return size(root)


class _Budget:
    """Counts the values built from one document, aliases expanded (an alias bomb is refused)."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.left = fileio.limit("yaml_nodes")

    def take(self, node: yaml.Node) -> None:
        self.left -= 1
        if self.left < 0:
            raise fileio.limit_error(
                Loc(self.file, *_pos(node)), "yaml_nodes", "the number of YAML values (aliases expanded)"
            )


def _build(
    loader: yaml.SafeLoader, node: yaml.Node, path: PathKey, marks: Marks, depth: int, budget: _Budget
) -> Any:
    if depth > 200:
        raise SNSError.at(Loc(marks.file, *_pos(node)), "YAML nesting is too deep", "≤ 200 levels")
    budget.take(node)
    marks.values[path] = _pos(node)
    if isinstance(node, yaml.MappingNode):
        if node.tag not in ("tag:yaml.org,2002:map",):
            raise SNSError.at(
                Loc(marks.file, *_pos(node)),
                f"YAML tag '{escape_controls(node.tag)}' is not allowed",
                "a plain mapping",
            )
        out: dict[str, Any] = {}
        first_seen: dict[str, tuple[int, int]] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise SNSError.at(
                    Loc(marks.file, *_pos(key_node)),
                    "YAML merge keys ('<<') are not supported",
                    "explicit keys",
                )
            if not isinstance(key_node, yaml.ScalarNode):
                raise SNSError.at(
                    Loc(marks.file, *_pos(key_node)), "a mapping key is a list or a mapping", "a string key"
                )
            key = _build(loader, key_node, path + ("__key__",), marks, depth + 1, budget)
            marks.values.pop(path + ("__key__",), None)
            if isinstance(key, bool) or not isinstance(key, str | int):
                raise SNSError.at(
                    Loc(marks.file, *_pos(key_node)),
                    f"mapping key {key!r} is not a name",
                    "a string key (quote it to use it as a name)",
                )
            key = str(key)
            if key in first_seen:
                line, col = first_seen[key]
                raise SNSError.at(
                    Loc(marks.file, *_pos(key_node)),
                    f"duplicate key '{key}' (first defined at line {line}, column {col})",
                    "each key once per mapping",
                )
            first_seen[key] = _pos(key_node)
            marks.keys[path + (key,)] = _pos(key_node)
            out[key] = _build(loader, value_node, path + (key,), marks, depth + 1, budget)
        return out
    if isinstance(node, yaml.SequenceNode):
        if node.tag != "tag:yaml.org,2002:seq":
            raise SNSError.at(
                Loc(marks.file, *_pos(node)),
                f"YAML tag '{escape_controls(node.tag)}' is not allowed",
                "a plain list",
            )
        return [_build(loader, n, path + (i,), marks, depth + 1, budget) for i, n in enumerate(node.value)]
    if isinstance(node, yaml.ScalarNode) and node.style in ("'", '"'):
        marks.quoted.add(path)
    return _construct_scalar(loader, node, marks)


def _too_deep(text: str, file: str) -> SNSError:
    """Where nesting first exceeds 200 levels (found by scanning tokens, which is not recursive)."""
    depth = 0
    loader = CoreLoader(text)
    opening = (
        yaml.FlowSequenceStartToken,
        yaml.FlowMappingStartToken,
        yaml.BlockSequenceStartToken,
        yaml.BlockMappingStartToken,
    )
    closing = (yaml.FlowSequenceEndToken, yaml.FlowMappingEndToken, yaml.BlockEndToken)
    try:
        while True:
            tok = loader.get_token()
            if tok is None:
                break
            if isinstance(tok, opening):
                depth += 1
                if depth > 200:
                    m = tok.start_mark
                    return SNSError.at(
                        Loc(file, m.line + 1, m.column + 1), "YAML nesting is too deep", "≤ 200 levels"
                    )
            elif isinstance(tok, closing):
                depth -= 1
    except (yaml.YAMLError, RecursionError):
        pass
    finally:
        loader.dispose()
    return SNSError.at(Loc(file, 1, 1), "YAML nesting is too deep", "≤ 200 levels")


def _reader_error(exc: yaml.reader.ReaderError, text: str, file: str) -> SNSError:
    """A control character or other unreadable character, at its line and column."""
    pos = max(0, min(int(exc.position), len(text)))
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    char = exc.character if isinstance(exc.character, str) else chr(exc.character)
    return SNSError.at(
        Loc(file, line, col), f"character U+{ord(char):04X} is not allowed in YAML", "printable text"
    )


_FALLBACK = object()
_SLOW_ERRORS_UP_TO = 1 << 20  # a broken file this small is re-read by PyYAML for its messages

if getattr(yaml, "__with_libyaml__", False):
    from yaml.cyaml import CParser

    class _CCoreLoader(CParser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        """libyaml's parser and composer (C, ~50x faster) with the core-schema resolvers."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    _CCoreLoader.yaml_implicit_resolvers = CoreLoader.yaml_implicit_resolvers
else:  # pragma: no cover - PyYAML without libyaml
    _CCoreLoader = None

_OPEN_EVENTS = (yaml.SequenceStartEvent, yaml.MappingStartEvent)
_CLOSE_EVENTS = (yaml.SequenceEndEvent, yaml.MappingEndEvent)


def _fast_compose(text: str, file: str) -> Any:
    """The root node composed by libyaml, after a streaming pass over its events has checked the
    number of values and the nesting depth (so that neither the C composer's recursion nor its
    node tree can grow without bound). ``_FALLBACK`` when PyYAML should parse it instead: no
    libyaml, a tab, a BOM or a character PyYAML refuses, or a syntax error whose PyYAML message is
    wanted. Both paths give the same data, positions and errors (checked by
    tests/test_hardening_yaml_paths.py over mutants of every YAML file of the repository)."""
    if (
        _CCoreLoader is None
        or "\t" in text
        or "\ufeff" in text
        or yaml.reader.Reader.NON_PRINTABLE.search(text)
    ):
        return _FALLBACK  # libyaml accepts some tabs PyYAML refuses, and counts a BOM's column otherwise
    left = fileio.limit("yaml_nodes")
    depth = 0
    events = _CCoreLoader(text)
    try:
        while True:
            ev = events.get_event()
            if ev is None or isinstance(ev, yaml.StreamEndEvent):
                break
            if isinstance(ev, _OPEN_EVENTS):
                depth += 1
                if depth > 200:
                    m = ev.start_mark
                    raise SNSError.at(
                        Loc(file, m.line + 1, m.column + 1), "YAML nesting is too deep", "≤ 200 levels"
                    )
            elif isinstance(ev, _CLOSE_EVENTS):
                depth -= 1
                continue
            elif not isinstance(ev, yaml.ScalarEvent | yaml.AliasEvent):
                continue
            left -= 1
            if left < 0:
                m = ev.start_mark
                raise fileio.limit_error(
                    Loc(file, m.line + 1, m.column + 1), "yaml_nodes", "the number of YAML values"
                )
    except yaml.MarkedYAMLError as exc:
        if len(text) <= _SLOW_ERRORS_UP_TO:
            return _FALLBACK
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = _short(str(exc.problem or exc.context or "invalid YAML"), 100)
        raise SNSError.at(Loc(file, line, col), f"YAML syntax error: {problem}", "valid YAML") from None
    except yaml.YAMLError:
        return _FALLBACK
    finally:
        events.dispose()
    loader = _CCoreLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.YAMLError:
        return _FALLBACK
    finally:
        loader.dispose()
    _align_empty_scalars(root, text)
    return root


def _align_empty_scalars(root: Any, text: str) -> None:
    """libyaml places an empty value in a flow collection (``{a: , b: 1}``) after the spaces that
    follow its colon, PyYAML right after the colon: use PyYAML's position."""
    seen: set[int] = set()
    todo = [root] if root is not None else []
    while todo:
        node = todo.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                todo += [k, v]
        elif isinstance(node, yaml.SequenceNode):
            todo += node.value
        elif node.value == "" and not node.style:
            m = node.start_mark
            i = m.index
            if 0 < i < len(text) and text[i] in ",}]" and text[i - 1] == " ":
                j = i
                while j > 0 and text[j - 1] == " ":
                    j -= 1
                node.start_mark = yaml.Mark(m.name, j, m.line, m.column - (i - j), None, None)


def parse_yaml(text: str, file: str) -> tuple[Any, Marks]:
    """Parse one YAML document from text; returns (data, marks).

    ``data`` is plain dicts, lists, strings, numbers, booleans and None (an empty document is
    ``{}``); ``marks`` maps each path to its 1-based line and column in ``file`` (the name used
    in messages). Raises SNSError at the position of the problem for a syntax error, an
    unreadable character, a duplicate key, a tag other than the core ones, nesting deeper than
    200 levels or more values than the ``yaml_nodes`` limit (aliases counted as expanded).
    """
    marks = Marks(file, text=text)
    root = _fast_compose(text, file)
    if root is not _FALLBACK:
        return _from_root(root, text, file, marks)
    try:
        loader = CoreLoader(text)
    except yaml.reader.ReaderError as exc:
        raise _reader_error(exc, text, file) from None
    loader.sns_nodes_left = fileio.limit("yaml_nodes")
    loader.sns_file = file
    try:
        try:
            root = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
            problem = _short(str(exc.problem or exc.context or "invalid YAML"), 100)
            raise SNSError(
                Diagnostic(Loc(file, line, col), f"YAML syntax error: {problem}", "valid YAML")
            ) from None
        except yaml.reader.ReaderError as exc:
            raise _reader_error(exc, text, file) from None
        except yaml.YAMLError:
            raise SNSError.at(Loc(file, 1, 1), "YAML error", "valid YAML") from None
        except RecursionError:
            raise _too_deep(text, file) from None
    finally:
        loader.dispose()
    return _from_root(root, text, file, marks)


def _from_root(root: Any, text: str, file: str, marks: Marks) -> tuple[Any, Marks]:
    """Plain data from a composed node tree (aliases counted as expanded)."""
    if root is None:
        return {}, marks
    try:
        total = _expanded_size(root)
        if total > fileio.limit("yaml_nodes"):
            raise fileio.limit_error(
                Loc(file, 1, 1), "yaml_nodes", f"the document's {total:,} values (aliases expanded)"
            )
        data = _build(None, root, (), marks, 0, _Budget(file))
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        raise SNSError.at(
            Loc(file, line, col), f"YAML value error: {exc.problem}", "a plain YAML value"
        ) from None
    except RecursionError:
        raise _too_deep(text, file) from None
    return data, marks


def load_yaml(path: str | Path, display: str | None = None, loc: Loc | None = None) -> tuple[Any, Marks]:
    """Read and parse a YAML file; a missing, unreadable, special (FIFO, device) or oversized file
    is an :class:`SNSError` (at ``loc``, e.g. the import that names it, if given)."""
    name = display or str(path)
    text = fileio.read_input_text(path, loc or Loc(name), "YAML file", name)
    return parse_yaml(text, name)
