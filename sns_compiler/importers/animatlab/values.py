"""Reading numbers from AnimatLab elements: plain numbers (.asim) and scaled triples (.aproj).

A GUI project stores a quantity as ``<X Value="0.05" Scale="micro" Actual="5e-008"/>``: the
number shown in the GUI, its SI prefix and the SI value. The importer converts ``Value × 10^prefix``
to the unit the simulator uses with decimal arithmetic, so that e.g. 0.05 µS stays exactly 0.05
(``Actual`` / 1e-6 would give 0.049999999999999996); ``Actual`` is used only when ``Value`` or
``Scale`` is missing, and a triple whose parts disagree is an error.
"""

from __future__ import annotations

import math
from decimal import Decimal, InvalidOperation

from ...errors import Loc, SNSError
from .xmlread import XNode

#: AnimatLab's scale names (ScaledNumber.enumNumericScale) and their powers of ten
SCALES = {
    "none": 0,
    "tera": 12,
    "kilo": 3,
    "mega": 6,
    "giga": 9,
    "centi": -2,
    "milli": -3,
    "micro": -6,
    "nano": -9,
    "pico": -12,
    "femto": -15,
}


def loc_of(node: XNode, filename: str) -> Loc:
    """The file position of an element."""
    return Loc(filename, node.line, node.col)


def field_locs(node: XNode, filename: str, **tags: str) -> dict[str, Loc]:
    """{key: position of the child element tag} for the children present (``key=tag``)."""
    out = {}
    for key, tag in tags.items():
        c = node.child(tag)
        if c is not None:
            out[key] = loc_of(c, filename)
    return out


def _decimal(text: str, node: XNode, filename: str, what: str) -> Decimal:
    try:
        d = Decimal(text.strip())
    except (InvalidOperation, AttributeError):
        raise SNSError.at(
            loc_of(node, filename), f"<{node.tag}> {what} '{text}' is not a number", "a decimal number"
        ) from None
    if not d.is_finite():
        raise SNSError.at(loc_of(node, filename), f"<{node.tag}> {what} is not finite", "a finite number")
    return d


def _finite(d: Decimal, node: XNode, filename: str) -> float:
    x = float(d)
    if not math.isfinite(x) or (x == 0.0 and d != 0):
        raise SNSError.at(
            loc_of(node, filename),
            f"<{node.tag}> {d} is out of the range of a double-precision number",
            "a number between ±1e-300 and ±1e300",
        )
    return x


def plain(
    node: XNode | None, filename: str, default: float | None = None, owner: XNode | None = None, tag: str = ""
) -> float:
    """The number in a plain element ``<X>-60</X>``; ``default`` when the element is absent."""
    if node is None:
        if default is None:
            where = owner if owner is not None else None
            raise SNSError.at(
                loc_of(where, filename) if where is not None else Loc(filename),
                f"<{owner.tag if owner is not None else '?'}> has no <{tag}>",
                f"a <{tag}> element",
            )
        return default
    return _finite(_decimal(node.text, node, filename, "value"), node, filename)


def scaled(
    node: XNode | None,
    filename: str,
    to_power: int,
    default: float | None = None,
    owner: XNode | None = None,
    tag: str = "",
) -> float:
    """An .aproj quantity in the unit 10^``to_power`` of its SI unit (e.g. -3 for mV, ms).

    Reads ``Value`` and ``Scale`` (exact decimal conversion), or ``Actual``; a plain element text is
    taken as the SI value. ``default`` (already in the target unit) when the element is absent.
    """
    if node is None:
        return plain(None, filename, default, owner, tag)
    a = node.attrib
    si: Decimal | None = None
    if "Value" in a and "Scale" in a:
        scale = a["Scale"].strip().lower()
        if scale not in SCALES:
            raise SNSError.at(
                loc_of(node, filename),
                f"<{node.tag}> has the unknown Scale '{a['Scale']}'",
                "one of " + ", ".join(sorted(SCALES)),
            )
        value = _decimal(a["Value"], node, filename, "Value")
        si = value.scaleb(SCALES[scale])
        if "Actual" in a:
            actual = _decimal(a["Actual"], node, filename, "Actual")
            if not math.isclose(float(actual), float(si), rel_tol=1e-5, abs_tol=1e-300):
                raise SNSError.at(
                    loc_of(node, filename),
                    f"<{node.tag}> Value {a['Value']} {a['Scale']} and Actual {a['Actual']} disagree",
                    "a consistent Value, Scale and Actual",
                )
    elif "Actual" in a:
        si = _decimal(a["Actual"], node, filename, "Actual")
    else:
        si = _decimal(node.text, node, filename, "value")
    return _finite(si.scaleb(-to_power), node, filename)


def boolean(node: XNode | None, filename: str, default: bool) -> bool:
    """``True``/``False`` (any case; also 1/0) in an element; ``default`` when absent."""
    if node is None or node.text == "":
        return default
    t = node.text.strip().lower()
    if t in ("true", "1"):
        return True
    if t in ("false", "0"):
        return False
    raise SNSError.at(loc_of(node, filename), f"<{node.tag}> '{node.text}' is not a boolean", "True or False")


def integer(node: XNode | None, filename: str, default: int | None = None) -> int | None:
    """An integer element (e.g. a connexion's Type); ``default`` when absent."""
    if node is None:
        return default
    try:
        return int(node.text.strip())
    except ValueError:
        raise SNSError.at(
            loc_of(node, filename), f"<{node.tag}> '{node.text}' is not an integer", "an integer"
        ) from None
