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


def _data_path(data: Any, loc: tuple[Any, ...], keep_last: bool) -> tuple[str | int, ...]:
    """The part of a pydantic location that exists in the data (drops union-member tags)."""
    out: list[str | int] = []
    current = data
    for k, part in enumerate(loc):
        last = k == len(loc) - 1
        if isinstance(current, dict) and isinstance(part, str) and part in current:
            out.append(part)
            current = current[part]
        elif isinstance(current, list) and isinstance(part, int) and 0 <= part < len(current):
            out.append(part)
            current = current[part]
        elif last and keep_last and isinstance(part, str | int):
            out.append(part)
    return tuple(out)


_RANGE_KINDS = {
    "greater_than",
    "greater_than_equal",
    "less_than",
    "less_than_equal",
    "string_pattern_mismatch",
    "too_short",
    "too_long",
    "literal_error",
    "enum",
    "finite_number",
}


def errors_to_diagnostics(
    exc: pydantic.ValidationError,
    model: type[BaseModel],
    marks: Marks,
    prefix: tuple = (),
    data: Any = None,
) -> list[Diagnostic]:
    """Turn a pydantic ValidationError into positioned diagnostics (one per place)."""
    diags: list[Diagnostic] = []
    plain: dict[tuple, list[dict[str, Any]]] = {}
    for err in exc.errors(include_url=False):
        kind = err["type"]
        raw_loc = tuple(err["loc"])
        if data is not None:
            path = _data_path(data, raw_loc, keep_last=kind in ("extra_forbidden", "missing"))
        else:
            path = _clean_loc(raw_loc)
        full = tuple(prefix) + path
        if kind == "extra_forbidden":
            key = path[-1] if path else "?"
            parent = _model_at(model, _clean_loc(raw_loc)[:-1])
            names = [f.alias or n for n, f in parent.model_fields.items()] if parent else []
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
        plain.setdefault(full, []).append(err)
    # a union reports once per alternative: keep the most specific place, merge alternatives
    places = list(plain)
    for full in places:
        if any(other != full and other[: len(full)] == full for other in places):
            continue  # a deeper error explains this one
        errs = plain[full]
        what = ".".join(str(p) for p in full[len(prefix) :]) or "document"
        found = _found(errs[0].get("input"))
        expected_parts: list[str] = []
        messages: list[str] = []
        for err in errs:
            kind = err["type"]
            msg = err["msg"]
            for head in ("Value error, ", "Assertion failed, "):
                if msg.startswith(head):
                    msg = msg[len(head) :]
            if kind in _EXPECTED and _EXPECTED[kind]:
                expected_parts.append(_EXPECTED[kind])
            elif kind in _RANGE_KINDS or msg.startswith("Input should be"):
                expected_parts.append(msg.replace("Input should be ", "").replace("String should match ", ""))
            else:
                messages.append(msg)
        expected = " or ".join(dict.fromkeys(expected_parts))
        if messages:
            text = f"'{what}': " + "; ".join(dict.fromkeys(messages))
        else:
            text = f"'{what}': found {found}"
        diags.append(Diagnostic(marks.loc(full), text, expected or "a valid value (see the schema)"))
    return diags


def validate(model: type[M], data: Any, marks: Marks, prefix: tuple = ()) -> M:
    """Validate ``data`` (at ``prefix`` inside the document) or raise SNSError with positions.

    Args:
        model: the pydantic model the data must satisfy.
        data: plain data as read from YAML.
        marks: line and column of every value of the document.
        prefix: the YAML path of ``data`` inside the document (for the positions).

    Returns:
        The validated model instance.

    Raises:
        SNSError: one diagnostic per wrong place (unknown key with a suggestion, missing key,
            wrong value with what was found and what is expected), each at its file:line:col.
    """
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise SNSError(errors_to_diagnostics(exc, model, marks, prefix, data)) from None
