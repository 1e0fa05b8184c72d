"""Values of command-line flags shared by the subcommands (``sns run``, ``sns walk``, the closed
loop, the design tools): NAME=VALUE parameters and quantities with units. Errors are at the flag."""

from __future__ import annotations

from .errors import Loc, SNSError


def parse_quantity(text: str, dim: str, flag: str) -> float:
    """A flag's quantity with its unit, in the project's canonical units.

    Args:
        text: the value as given, e.g. ``"5s"``, ``"200 ms"``.
        dim: its dimension, a name in :data:`sns_compiler.units.DIMENSIONS` (``"time"``,
            ``"current"``, ...).
        flag: the flag, where an error is reported.

    Returns:
        The value in the canonical unit of ``dim`` (time: ms; voltage: mV; current: nA;
        conductance: µS; capacitance: nF).

    Raises:
        SNSError: at ``flag`` (the column of the problem in the value), for text that is not a
            quantity of that dimension.
    """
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
    """``--param NAME=VALUE`` items as a dict; the value is split at the first ``=`` and may
    hold more, and both sides are stripped. Values stay text (units are read where they apply).

    Args:
        items: the flag's values (None when absent).
        flag: the flag, where an error is reported.

    Returns:
        Name -> value text; a later item overrides an earlier one of the same name.

    Raises:
        SNSError: an item without ``=``.
    """
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise SNSError.at(Loc(flag), f"'{item}' is not NAME=VALUE", "e.g. --param delta='0.1 mV'")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
