"""Shared helpers of the design tools: atomic writes, YAML output, quantities."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .. import fileio
from ..errors import Loc, SNSError

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` atomically (:func:`sns_compiler.fileio.atomic_write_text`); the design tools
    create missing directories of their outputs (documented in ``sns design --help``)."""
    return fileio.atomic_write_text(path, text, make_parents=True)


def write_yaml(path: str | Path, data: Any, header: str = "") -> Path:
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=110)
    if header:
        text = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines()) + text
    return atomic_write_text(path, text)


def read_yaml(path: str | Path, what: str) -> Any:
    p = Path(path)
    if not p.is_file():
        raise SNSError.at(Loc(str(p)), f"{what} not found", f"run the stage that writes {p.name} first")
    with open(p, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def q(value: float, unit: str) -> str:
    """A quantity string as the mapping files use them."""
    return f"{value:.6g} {unit}"


def leg_of(joint: str) -> str:
    return joint.split("_", 1)[0]
