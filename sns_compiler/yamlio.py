"""Safe YAML loading that keeps the position of every node.

Only YAML's core types are built (no tag ever constructs a Python object). Duplicate keys, which
PyYAML silently lets the last one win, are errors. The result is plain data plus a
:class:`Marks` table from a path (tuple of keys and indices) to the node's position.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import Diagnostic, Loc, SNSError

PathKey = tuple[str | int, ...]


@dataclass
class Marks:
    """Positions of values and keys in one YAML document."""

    file: str
    values: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    keys: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    quoted: set[PathKey] = field(default_factory=set)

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


_SCALAR = yaml.SafeLoader


def _pos(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


def _construct_scalar(loader: yaml.SafeLoader, node: yaml.ScalarNode, marks: Marks) -> Any:
    tag = node.tag
    if tag.startswith("tag:yaml.org,2002:") and tag.rsplit(":", 1)[1] in {
        "str",
        "int",
        "float",
        "bool",
        "null",
    }:
        value = loader.construct_object(node, deep=True)
        if isinstance(value, float) and value != value:  # keep NaN out of quantities
            return value
        return value
    raise SNSError.at(
        Loc(marks.file, *_pos(node)),
        f"YAML tag '{tag}' is not allowed",
        "plain YAML values (strings, numbers, booleans, lists, mappings)",
    )


def _build(loader: yaml.SafeLoader, node: yaml.Node, path: PathKey, marks: Marks, depth: int) -> Any:
    if depth > 200:
        raise SNSError.at(Loc(marks.file, *_pos(node)), "YAML nesting is too deep", "≤ 200 levels")
    marks.values[path] = _pos(node)
    if isinstance(node, yaml.MappingNode):
        if node.tag not in ("tag:yaml.org,2002:map",):
            raise SNSError.at(
                Loc(marks.file, *_pos(node)), f"YAML tag '{node.tag}' is not allowed", "a plain mapping"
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
            key = _build(loader, key_node, path + ("__key__",), marks, depth + 1)
            marks.values.pop(path + ("__key__",), None)
            if isinstance(key, bool) or not isinstance(key, str | int | float):
                raise SNSError.at(
                    Loc(marks.file, *_pos(key_node)), f"mapping key {key!r} is not a name", "a string key"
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
            out[key] = _build(loader, value_node, path + (key,), marks, depth + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        if node.tag != "tag:yaml.org,2002:seq":
            raise SNSError.at(
                Loc(marks.file, *_pos(node)), f"YAML tag '{node.tag}' is not allowed", "a plain list"
            )
        return [_build(loader, n, path + (i,), marks, depth + 1) for i, n in enumerate(node.value)]
    if isinstance(node, yaml.ScalarNode) and node.style in ("'", '"'):
        marks.quoted.add(path)
    return _construct_scalar(loader, node, marks)


def _reader_error(exc: yaml.reader.ReaderError, text: str, file: str) -> SNSError:
    """A control character or other unreadable character, at its line and column."""
    pos = max(0, min(int(exc.position), len(text)))
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    char = exc.character if isinstance(exc.character, str) else chr(exc.character)
    return SNSError.at(
        Loc(file, line, col), f"character U+{ord(char):04X} is not allowed in YAML", "printable text"
    )


def parse_yaml(text: str, file: str) -> tuple[Any, Marks]:
    """Parse one YAML document from text; returns (data, marks)."""
    marks = Marks(file)
    try:
        loader = yaml.SafeLoader(text)
    except yaml.reader.ReaderError as exc:
        raise _reader_error(exc, text, file) from None
    try:
        try:
            root = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
            problem = exc.problem or exc.context or "invalid YAML"
            raise SNSError(
                Diagnostic(Loc(file, line, col), f"YAML syntax error: {problem}", "valid YAML")
            ) from None
        except yaml.reader.ReaderError as exc:
            raise _reader_error(exc, text, file) from None
        except yaml.YAMLError as exc:
            raise SNSError.at(Loc(file, 1, 1), f"YAML error: {exc}", "valid YAML") from None
        if root is None:
            return {}, marks
        try:
            data = _build(loader, root, (), marks, 0)
        except yaml.constructor.ConstructorError as exc:
            mark = exc.problem_mark
            line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
            raise SNSError.at(
                Loc(file, line, col), f"YAML value error: {exc.problem}", "a plain YAML value"
            ) from None
        except RecursionError:
            raise SNSError.at(Loc(file, 1, 1), "YAML nesting is too deep", "≤ 200 levels") from None
    finally:
        loader.dispose()
    return data, marks


def load_yaml(path: str | Path, display: str | None = None) -> tuple[Any, Marks]:
    """Read and parse a YAML file; a missing or unreadable file is an :class:`SNSError`."""
    p = Path(path)
    name = display or str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SNSError.at(Loc(name), "file not found", "an existing YAML file") from None
    except IsADirectoryError:
        raise SNSError.at(Loc(name), "is a directory", "a YAML file") from None
    except UnicodeDecodeError as exc:
        raise SNSError.at(Loc(name, 1, 1), f"not UTF-8 text ({exc.reason})", "a UTF-8 YAML file") from None
    except OSError as exc:
        raise SNSError.at(Loc(name), f"cannot read file ({exc.strerror})", "a readable file") from None
    return parse_yaml(text, name)
