"""Values of command-line flags shared by the subcommands (``sns run``, ``sns walk``, the closed
loop): NAME=VALUE parameters, quantities with units, output paths. Errors are at the flag."""

from __future__ import annotations

from .errors import Loc, SNSError


def parse_quantity(text: str, dim: str, flag: str) -> float:
    """A quantity of dimension ``dim`` in canonical units (time: ms), or an SNSError at ``flag``."""
    from .units import UnitError
    from .units import parse_quantity as _parse

    try:
        return _parse(text, dim).value
    except UnitError as exc:
        raise SNSError.at(
            Loc(flag, 1, exc.offset + 1),
            f"{flag} {text!r}: {exc.message}",
            f"a {dim} such as " + {"time": "'5 s' or '200 ms'"}.get(dim, "a quantity"),
        ) from None


def parse_params(items: list[str] | None, flag: str = "--param") -> dict[str, str]:
    """``NAME=VALUE`` items (the value may contain '=') as a dict."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise SNSError.at(Loc(flag), f"'{item}' is not NAME=VALUE", "e.g. --param delta='0.1 mV'")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
