"""Validate plain YAML data against a pydantic model; map every error to file:line:col."""

from __future__ import annotations

import typing
from typing import Any, TypeVar

import pydantic
from pydantic import BaseModel

from .errors import Diagnostic, SNSError, did_you_mean
from .yamlio import Marks

M = TypeVar("M", bound=BaseModel)

_EXPECTED = {
    "missing": "this required key",
    "extra_forbidden": "one of the known keys",
    "string_type": "a string",
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "dict_type": "a mapping",
    "list_type": "a list",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "literal_error": "",
    "greater_than": "",
    "value_error": "",
}


def _clean_loc(loc: tuple[Any, ...]) -> tuple[str | int, ...]:
    """Drop pydantic's union/validator tags from a location."""
    out: list[str | int] = []
    for part in loc:
        if isinstance(part, str) and ("[" in part or part.startswith("function-")):
            continue
        out.append(part)
    return tuple(out)


def _model_at(model: type[BaseModel], path: tuple[str | int, ...]) -> type[BaseModel] | None:
    """The pydantic model class that describes the mapping at ``path`` (best effort)."""
    current: Any = model
    for part in path:
        current = _unwrap(current)
        if isinstance(current, type) and issubclass(current, BaseModel):
            field = current.model_fields.get(str(part))
            if field is None:
                field = next((f for f in current.model_fields.values() if f.alias == part), None)
            if field is None:
                return None
            current = field.annotation
        else:
            args = typing.get_args(current)
            origin = typing.get_origin(current)
            if origin in (dict, typing.Mapping) and len(args) == 2:
                current = args[1]
            elif origin in (list, tuple) and args:
                current = args[0]
            else:
                return None
    current = _unwrap(current)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return current
    return None


def _unwrap(tp: Any) -> Any:
    """Strip Optional/Annotated/Union-with-None down to the model type if there is one."""
    for _ in range(5):
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
            continue
        if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
            models = [a for a in typing.get_args(tp) if isinstance(a, type) and issubclass(a, BaseModel)]
            if len(models) == 1:
                return models[0]
            others = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(others) == 1:
                tp = others[0]
                continue
        break
    return tp


def _found(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def errors_to_diagnostics(
    exc: pydantic.ValidationError, model: type[BaseModel], marks: Marks, prefix: tuple = ()
) -> list[Diagnostic]:
    """Turn a pydantic ValidationError into positioned diagnostics."""
    diags: list[Diagnostic] = []
    seen: set[tuple] = set()
    for err in exc.errors(include_url=False):
        path = _clean_loc(tuple(err["loc"]))
        kind = err["type"]
        full = tuple(prefix) + path
        if kind == "extra_forbidden":
            key = path[-1] if path else "?"
            parent = _model_at(model, path[:-1])
            names = list(parent.model_fields) if parent else []
            hint = did_you_mean(str(key), names)
            expected = "one of: " + ", ".join(names) if names else "a known key"
            diags.append(Diagnostic(marks.loc(full, key=True), f"unknown key '{key}'{hint}", expected))
            continue
        if kind == "missing":
            key = path[-1] if path else "?"
            diags.append(
                Diagnostic(marks.loc(full[:-1]), f"missing required key '{key}'", f"a '{key}' entry")
            )
            continue
        sig = (full, kind)
        if sig in seen:
            continue
        seen.add(sig)
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if msg.startswith("Assertion failed, "):
            msg = msg[len("Assertion failed, ") :]
        what = ".".join(str(p) for p in path) or "document"
        expected = _EXPECTED.get(kind, "")
        if kind in ("literal_error",):
            expected = msg.replace("Input should be ", "")
            msg = f"'{what}': invalid value {_found(err.get('input'))}"
        elif expected:
            msg = f"'{what}': found {_found(err.get('input'))}"
            if kind not in ("missing",) and "Input should" not in err["msg"]:
                msg = f"'{what}': {err['msg']}"
        else:
            msg = f"'{what}': {msg}"
        diags.append(Diagnostic(marks.loc(full), msg, expected))
    # Union errors report once per alternative; keep the first per location.
    unique: dict[Any, Diagnostic] = {}
    for d in diags:
        unique.setdefault((d.loc, d.message.split(":")[0]), d)
    return list(unique.values())


def validate(model: type[M], data: Any, marks: Marks, prefix: tuple = ()) -> M:
    """Validate ``data`` (at ``prefix`` inside the document) or raise SNSError with positions."""
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise SNSError(errors_to_diagnostics(exc, model, marks, prefix)) from None
